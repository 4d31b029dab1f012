"""The robot's own occupancy: the kernel against its slow definition, ways through doorways and
around walls, and targets walled off."""

import dataclasses
import math

import numpy as np

from services.advisors.find_a_way import FindAWay
from services.advisors.panel import situation
from services.advisors.sensed import SensedMap
from services.simulator.core import Simulator
from shared.config import Config, apply_overrides
from shared.messages import Pose
from tests.helpers.simulation import box_world, cluttered_world

CFG = Config()
# two rooms 10 x 6 m joined by a 1.2 m doorway in the wall at x = 10 (y from 2.4 to 3.6)
TWO_ROOMS = box_world(20.0, 6.0, extra=[[10.0, 0.0, 10.0, 2.4], [10.0, 3.6, 10.0, 6.0]])
# the same, the doorway closed
CLOSED = box_world(20.0, 6.0, extra=[[10.0, 0.0, 10.0, 6.0]])


def views(world, poses):
    """One view from each pose, numbered as consecutive steps (a map ignores a repeated step)."""
    sim = Simulator(world, CFG)
    return [dataclasses.replace(sim.reset("t", Pose(*p)), step=k) for k, p in enumerate(poses)]


def test_the_observe_kernel_marks_exactly_the_cells_of_the_per_beam_reference():
    for world, poses in ((TWO_ROOMS, [(3.0, 3.0, 0.0), (8.0, 2.0, 2.5)]),
                         (cluttered_world(), [(1.5, 1.5, 0.3), (20.0, 15.0, -1.0)])):
        fast, slow = SensedMap(world.bounds), SensedMap(world.bounds)
        for v in views(world, poses):
            fast.observe(v)
            slow.observe_reference(v)
        assert fast.hit.any() and fast.seen.any()
        assert np.array_equal(fast.hits, slow.hits) and np.array_equal(fast.passes, slow.passes)
        assert np.array_equal(fast.hit, slow.hit) and np.array_equal(fast.seen, slow.seen)


def test_the_observe_kernel_equals_the_reference_on_noisy_views_with_dropouts_and_spurious_beams():
    from shared.config import load_config, noise_overrides

    noisy = load_config(overrides=noise_overrides("realistic"))
    world = cluttered_world()
    sim = Simulator(world, noisy)
    seen = [dataclasses.replace(sim.reset("t", Pose(*p)), step=k)
            for k, p in enumerate([(1.5, 1.5, 0.3), (20.0, 15.0, -1.0), (1.5, 2.0, 1.2)])]
    fast, slow = SensedMap(world.bounds, beam_stride=3), SensedMap(world.bounds, beam_stride=3)
    for v in seen:
        fast.observe(v)
        slow.observe_reference(v)
    assert (fast.passes % 1.5 == 0).all() and fast.passes.max() > 1.5  # stride 3: a pass weighs 1.5
    assert np.array_equal(fast.hits, slow.hits) and np.array_equal(fast.passes, slow.passes)
    assert np.array_equal(fast.hit, slow.hit) and np.array_equal(fast.seen, slow.seen)


def test_a_way_to_the_next_room_goes_through_the_doorway():
    m = SensedMap(TWO_ROOMS.bounds)
    for v in views(TWO_ROOMS, [(3.0, 3.0, 0.0), (8.0, 3.0, 0.0)]):
        m.observe(v)
    route = m.route((3.0, 3.0), (15.0, 1.0), 0.8)
    assert route is not None and math.dist(route[-1], (15.0, 1.0)) <= 0.8
    crossing = [p for a, p in zip(route, route[1:]) if (a[0] - 10.0) * (p[0] - 10.0) <= 0]
    assert crossing and all(2.4 + 0.3 < p[1] < 3.6 - 0.3 for p in crossing)  # through the door, clear of its jambs


def test_a_short_walk_down_the_field_takes_the_first_cells_of_the_whole_walk():
    """`downhill` with a limit reads only the field near the start: the cells it walks are the
    first ones of the unbounded walk, from starts on both sides of the doorway."""
    m = SensedMap(TWO_ROOMS.bounds)
    for v in views(TWO_ROOMS, [(3.0, 3.0, 0.0), (8.0, 3.0, 0.0)]):
        m.observe(v)
    field = m.cost_to_go((3.0, 3.0), (15.0, 1.0), 0.8)
    for start in ((3.0, 3.0), (9.2, 2.9), (6.0, 5.1)):
        whole = field.downhill(start)
        assert len(whole) > 30
        for limit in (1, 2, 7, 20, len(whole) + 5):
            assert field.downhill(start, limit=limit) == whole[:limit]


def test_a_target_behind_a_wall_seen_whole_is_enclosed_and_one_behind_unseen_space_is_not():
    closed = SensedMap(CLOSED.bounds)
    for v in views(CLOSED, [(3.0, 3.0, 0.0), (8.0, 1.0, 0.0), (8.0, 5.0, 0.0)]):
        closed.observe(v)
    assert closed.enclosed((3.0, 3.0), (15.0, 3.0), 0.8)
    assert closed.enclosed((3.0, 3.0), (-40.0, 3.0), 0.8)  # off the map
    glimpse = SensedMap(TWO_ROOMS.bounds)
    glimpse.observe(views(TWO_ROOMS, [(3.0, 3.0, math.pi)])[0])  # has not looked at the far wall yet
    assert not glimpse.enclosed((3.0, 3.0), (15.0, 3.0), 0.8)


def test_advisors_asked_about_a_target_behind_a_wall_seen_whole_answer_enclosed_and_give_no_advice():
    from services.advisors.panel import Panel
    from shared.messages import AdviseRequest, Point

    panel = Panel(CFG, CLOSED.bounds)
    seen = views(CLOSED, [(3.0, 3.0, 0.0), (8.0, 1.0, 0.0), (8.0, 5.0, 0.0)])
    for v in seen[:-1]:
        panel.observe(v)
    behind = panel.advise(AdviseRequest("t", seen[-1].step, Point(15.0, 3.0), enclosure_m=0.8), seen[-1])
    assert behind.ok and behind.enclosed and not behind.rulings and not behind.comments
    here = panel.advise(AdviseRequest("t", seen[-1].step, Point(5.0, 3.0), enclosure_m=0.8), seen[-1])
    assert not here.enclosed and here.rulings  # in the robot's own room: advice as usual
    unasked = panel.advise(AdviseRequest("t", seen[-1].step, Point(15.0, 3.0)), seen[-1])
    assert not unasked.enclosed and unasked.rulings  # not asked: the advisors do not check


def test_a_room_behind_a_door_too_narrow_for_the_body_is_walled_off_and_one_it_passes_never_is():
    # the body is 0.8 m wide; the routes keep its centre 0.3 m from walls, so a 0.55 m door stays
    # open to them, and the enclosure check grows the seen walls by the radius less 5 cm instead.
    # Wherever the door's jambs fall in their 0.1 m cells, a door the body passes stays open
    from services.advisors.panel import Panel
    from shared.messages import AdviseRequest, Point

    def asked(door_m: float, low: float):
        world = box_world(20.0, 6.0, extra=[[10.0, 0.0, 10.0, low], [10.0, low + door_m, 10.0, 6.0]])
        panel = Panel(CFG, world.bounds)
        seen = views(world, [(3.0, 3.0, 0.0), (8.0, 1.0, 0.0), (8.0, 5.0, 0.0), (9.0, 3.0, 0.0)])
        for v in seen[:-1]:
            panel.observe(v)
        reply = panel.advise(AdviseRequest("t", seen[-1].step, Point(15.0, 3.0), enclosure_m=0.8), seen[-1])
        return reply.enclosed, panel.sensed.enclosed((9.0, 3.0), (15.0, 3.0), 0.8)

    for low in (2.6, 2.63, 2.65, 2.68):
        assert asked(0.55, low) == (True, False)  # walled off; by the routes' clearance it was not
        assert asked(0.8, low) == (False, False) and asked(0.82, low) == (False, False)


def test_find_a_way_turns_toward_the_doorway_for_a_target_in_the_next_room():
    m = SensedMap(TWO_ROOMS.bounds)
    sim = Simulator(TWO_ROOMS, CFG)
    view = sim.reset("t", Pose(7.0, 1.0, 0.0))  # facing the wall beside the door
    m.observe(view)
    s = situation(view, (15.0, 1.0), CFG, sensed=m)
    ruling = FindAWay().rule(s)
    assert ruling.mandate is not None and ruling.mandate.kind in ("left", "forward")  # the door is up and left
    assert "the target" in ruling.reason


def test_find_a_way_whose_best_move_an_earlier_rule_vetoed_takes_the_best_move_left_standing():
    """GCWorld list 2, seed 0: the way ran 3.2 m ahead, AvoidObstacles struck the 3.2 m move, and
    FindAWay's mandate of it was lost to the vote, which took the robot back into a dead end.
    FindAWay now judges only what the rules before it left standing; when nothing standing gains,
    it leaves the decision to the vote without marking the spot as too tight."""
    m = SensedMap(TWO_ROOMS.bounds)
    view = Simulator(TWO_ROOMS, CFG).reset("t", Pose(7.0, 1.0, 0.0))
    m.observe(view)
    s = situation(view, (15.0, 1.0), CFG, sensed=m)
    first = FindAWay().rule(s).mandate
    assert first is not None
    second = FindAWay().rule(dataclasses.replace(s, vetoed=frozenset({first})))
    assert second.mandate is not None and second.mandate != first and "the target" in second.reason
    none_left = FindAWay().rule(dataclasses.replace(s, vetoed=frozenset(s.actions)))
    assert none_left.mandate is None and "vetoed" in none_left.reason
    assert m.blocks == 0  # a spot marked too tight would close the way through the door


def test_a_robot_no_nearer_its_target_long_after_marking_a_doorway_forgets_the_mark_and_looks_again():
    """GCWorld list 4, seed 0: the target 10 m away through a door; the body met the door at a bad
    angle, FindAWay marked it too tight, and the robot went 495 m round the rooms in 750 actions.
    When the way to the target has not got shorter for `forget_after` decisions and spots were marked
    during this target, the marks are forgotten and the way looked for again. (A mark that closes
    every way is forgotten by the search itself; this one leaves the door open.)"""
    m, sim = SensedMap(TWO_ROOMS.bounds), Simulator(TWO_ROOMS, CFG)
    m.observe(sim.reset("t", Pose(7.0, 1.0, 0.0)))
    way = FindAWay()
    way.params = dataclasses.replace(way.params, forget_after=5)

    def at(step):  # turning on the spot, a little more each decision (no pose recurs: not a cycle)
        view = dataclasses.replace(sim.reset("t", Pose(7.0, 1.0, 0.02 * step)), step=step)
        return situation(view, (15.0, 1.0), CFG, sensed=m)

    way.rule(at(1))  # the target begins: no marks yet
    m.block(9.0, 4.5, 0.3)  # a spot marked too tight (as FindAWay or Unwedge would); the door stays open
    reasons = [way.rule(at(k)).reason for k in range(2, 12)]
    assert not m.blocked.any() and any("forgot the marks" in r for r in reasons)
    assert "forgot" not in reasons[-1]  # once: the best way to go starts afresh


def test_a_doorway_the_body_keeps_failing_after_its_mark_was_forgotten_stays_marked():
    """Willow, list 2, seed 0: three doorways 0.74-0.76 m wide (the body: 0.8 m) lead from the
    robot's room toward its target; the laser sees through them, the 0.1 m cells cannot tell them
    from a door the body passes, and the body wedged in each, again and again, for 750 actions,
    its marks forgotten every 150 decisions. A spot failed a third time, each after its mark was
    forgotten, is kept: the body has failed it from three approaches."""
    m, sim = SensedMap(TWO_ROOMS.bounds, keep_marks_after=3), Simulator(TWO_ROOMS, CFG)  # as at f858192
    m.observe(sim.reset("t", Pose(7.0, 1.0, 0.0)))
    way = FindAWay()
    way.params = dataclasses.replace(way.params, forget_after=5)
    step = [1]

    def at():
        step[0] += 1
        view = dataclasses.replace(sim.reset("t", Pose(7.0, 1.0, 0.02 * step[0])), step=step[0])
        return situation(view, (15.0, 1.0), CFG, sensed=m)

    def marked(x, y):
        r, c = m.cell_of(x, y)
        return bool(m.blocked[int(r), int(c)])

    def until_forgotten():
        assert any("forgot the marks" in way.rule(at()).reason for _ in range(20))

    way.rule(at())
    m.block(9.0, 4.5, 0.3)
    m.block(9.1, 4.5, 0.3)  # the same wedging marks its spot twice: one failure
    until_forgotten()
    assert not m.blocked.any()
    m.block(9.1, 4.4, 0.3)  # the same doorway, failed again from another approach
    until_forgotten()
    assert not m.blocked.any()  # two failures: a door met at a bad angle may still be passed
    m.block(8.9, 4.5, 0.3)  # and a third time
    m.block(5.0, 1.5, 0.2)  # somewhere else, once
    m.block(5.1, 1.5, 0.2)  # (marked twice without being forgotten between: still one failure)
    until_forgotten()
    assert marked(9.0, 4.5) and not marked(5.0, 1.5)
    assert m.kept_spots() == [(9.0, 4.5)]
    twice = SensedMap(TWO_ROOMS.bounds)  # the default since a spot the body passes is cleared: two failures
    twice.block(9.0, 4.5, 0.3)
    twice.forget_blocks()
    twice.block(9.1, 4.4, 0.3)
    twice.forget_blocks()
    assert twice.kept_spots() == [(9.0, 4.5)]


def test_a_doorway_marked_too_tight_on_one_target_is_open_again_when_the_next_target_begins():
    """GCWorld, list 5, seed 0: FindAWay found no move that gained at a 0.83 m door (the body:
    0.8 m) on target 0 and marked it; the mark stayed, and target 7's way went 93 m round the
    hallways instead of 3 m through it. Such a mark is one approach's failure: with
    `sensed_forget_at_new_target: predicted` the panel forgets it when a new target begins. A
    spot where the body got wedged (Unwedge's) stays, as does one failed `sensed_keep_marks_after`
    times; with `all` the wedged one goes too, and with `none` (the default: on Willow, whose
    doors the body never passes, forgetting was slower) every mark stays."""
    from services.advisors.panel import Panel
    from shared.messages import AdviseRequest, Point

    def marks_after_the_next_target(cfg, failures: int, wedged: bool = False):
        panel = Panel(cfg, TWO_ROOMS.bounds)
        seen = views(TWO_ROOMS, [(3.0, 3.0, 0.0), (8.0, 3.0, 0.0), (8.5, 3.0, 0.0)])
        panel.advise(AdviseRequest("t", seen[0].step, Point(15.0, 3.0)), seen[0])
        for k in range(failures):  # each failure after the last mark was forgotten
            panel.sensed.block(5.0, 1.0, 0.3, wedged=wedged)  # a spot off the way (FindAWay forgets one across it)
            if k < failures - 1:
                panel.sensed.forget_blocks()
        panel.advise(AdviseRequest("t", seen[1].step, Point(15.0, 3.0)), seen[1])  # the same target
        before = panel.sensed.blocked.any()
        blocks = panel.sensed.blocks
        panel.advise(AdviseRequest("t", seen[2].step, Point(15.0, 5.0)), seen[2])  # the next one
        return before, panel.sensed.blocked.any(), panel.sensed.blocks > blocks

    predicted = apply_overrides(Config(), ["advisors.sensed_forget_at_new_target=predicted",
                                           "advisors.sensed_keep_marks_after=3"])
    assert marks_after_the_next_target(predicted, 1) == (True, False, True)  # forgotten; old ways are stale
    assert marks_after_the_next_target(predicted, 3) == (True, True, True)  # failed three times: kept
    assert marks_after_the_next_target(predicted, 1, wedged=True) == (True, True, True)  # the body got stuck there
    every = apply_overrides(Config(), ["advisors.sensed_forget_at_new_target=all"])
    assert marks_after_the_next_target(every, 1, wedged=True) == (True, False, True)
    assert CFG.advisors.sensed_forget_at_new_target == "none"  # the default: slower on Willow
    assert marks_after_the_next_target(CFG, 1) == (True, True, False)


def test_a_doorway_marked_too_tight_that_the_body_then_goes_through_is_open_again_and_its_failures_cleared():
    """GCWorld, list 5, seed 0: FindAWay marked a 0.83 m door too tight on target 0 and the body
    went through it four decisions later; the mark stayed, and later targets went round. A move
    that crosses a spot (from outside it to outside it, through it) unmarks it and clears its
    failures; a move that starts or stops in it (backing out of a wedging) does not."""
    def along(m, poses, first=0):
        for k, v in enumerate(views(TWO_ROOMS, poses)):
            m.observe(dataclasses.replace(v, step=first + k))

    m = SensedMap(TWO_ROOMS.bounds)
    along(m, [(8.0, 3.0, 0.0)])
    m.block(10.0, 3.0, 0.2)
    m.forget_blocks()
    m.block(10.0, 3.0, 0.2)  # failed twice
    along(m, [(9.9, 3.0, 0.0), (8.0, 3.0, 0.0)], first=1)  # stopped in it, then backed out
    assert m.blocked.any() and m.spots[0][3] == 2
    blocks = m.blocks
    along(m, [(9.5, 3.0, 0.0), (11.0, 3.05, 0.0)], first=3)  # through it
    assert not m.blocked.any() and m.spots[0][3] == 0 and m.blocks > blocks
    m.block(10.0, 3.0, 0.2)  # failed again: a first failure
    assert m.blocked.any() and m.spots[0][3] == 1
    kept = SensedMap(TWO_ROOMS.bounds, unmark_passed=False)
    kept.block(10.0, 3.0, 0.2)
    along(kept, [(9.5, 3.0, 0.0), (11.0, 3.05, 0.0)])
    assert kept.blocked.any()


def test_with_keep_marks_after_zero_every_mark_is_forgotten():
    m = SensedMap(TWO_ROOMS.bounds, keep_marks_after=0)
    for _ in range(3):
        m.block(9.0, 4.5, 0.3)
    m.forget_blocks()
    assert not m.blocked.any() and m.kept_spots() == []


def test_the_grid_graph_kernel_has_exactly_the_reference_edges_and_weights():
    from services.advisors.sensed import grid_graph, grid_graph_reference

    rng = np.random.default_rng(5)
    passable = rng.random((9, 13)) > 0.3
    cost = 1.0 + rng.random((9, 13))
    fast = grid_graph(passable, cost, 0.1).tocoo()
    got = {(int(i), int(j)): float(v) for i, j, v in zip(fast.row, fast.col, fast.data)}
    want = grid_graph_reference(passable, cost, 0.1)
    assert got.keys() == want.keys() and all(got[k] == want[k] for k in want)  # the same floats


def test_the_half_grid_graph_holds_each_reference_edge_once_and_gives_the_same_distances_to_the_bit():
    from scipy.sparse.csgraph import dijkstra

    from services.advisors.sensed import grid_graph, grid_graph_half, grid_graph_reference

    rng = np.random.default_rng(11)
    for shape in [(9, 13), (1, 7), (7, 1), (2, 2), (40, 31)]:
        passable = rng.random(shape) > 0.3
        cost = 1.0 + 3.0 * rng.random(shape)
        half = grid_graph_half(passable, cost, 0.1).tocoo()
        got = {(int(i), int(j)): float(v) for i, j, v in zip(half.row, half.col, half.data)}
        want = grid_graph_reference(passable, cost, 0.1)
        assert all(i < j for i, j in got)  # each edge from its earlier cell only
        assert set(got) | {(j, i) for i, j in got} == set(want)
        assert all(got[k] == want[k] == want[k[::-1]] for k in got)  # the same float both ways
        goals = np.flatnonzero(passable.ravel())[:3]
        if len(goals):
            full = dijkstra(grid_graph(passable, cost, 0.1), directed=True, indices=goals, min_only=True)
            fast = dijkstra(grid_graph_half(passable, cost, 0.1), directed=False, indices=goals, min_only=True)
            assert np.array_equal(full, fast)  # equal to the last bit, inf where no way


def test_the_disk_dilation_kernel_grows_walls_exactly_as_scipys_binary_dilation():
    from scipy import ndimage

    from services.advisors.sensed import _is_row_runs, dilate_disk

    rng = np.random.default_rng(7)
    for clearance, cell in [(0.3, 0.1), (0.35, 0.1), (0.45, 0.1), (0.2, 0.05), (0.05, 0.1), (0.4, 0.1)]:
        k = int(math.ceil(clearance / cell))
        d = np.arange(-k, k + 1)
        disk = np.hypot(*np.meshgrid(d, d, indexing="ij")) * cell <= clearance
        assert _is_row_runs(disk)
        for shape, density in [((40, 57), 0.02), ((31, 8), 0.2), ((3, 5), 0.5)]:
            mask = rng.random(shape) < density
            mask[0, 0] = mask[-1, -1] = True  # walls on the grid's edge grow only inward
            assert np.array_equal(dilate_disk(mask, disk), ndimage.binary_dilation(mask, structure=disk))
    ring = np.ones((5, 5), dtype=bool)
    ring[2, 2] = False
    assert not _is_row_runs(ring)  # not a disk: the sensed map falls back to scipy's


def test_a_spurious_short_reading_in_open_space_is_crossed_out_by_the_beams_around_it():
    # one beam reads 2 m in an empty room: its neighbours cross the cell it ended in, in that view
    # and in the next ones (a single-hit map keeps it as a wall for good)
    room = box_world(20.0, 20.0)
    first = views(room, [(3.0, 10.0, 0.0)])[0]
    r = first.ranges_array().copy()
    k = len(r) // 2
    r[k] = 2.0
    m = SensedMap(room.bounds)
    m.observe(dataclasses.replace(first, ranges=r.astype("<f4").tobytes()))
    a = float(first.angles()[k])
    cell = tuple(int(v) for v in m.cell_of(3.0 + 2.0 * math.cos(a), 10.0 + 2.0 * math.sin(a)))
    assert m.hits[cell] == 1 and not m.hit[cell]
    for v in views(room, [(3.0, 10.3, 0.0), (3.0, 9.7, 0.0), (4.0, 10.2, 0.0)]):
        m.observe(dataclasses.replace(v, step=v.step + 1))
    assert not m.hit[cell] and m.seen[cell]


def test_an_exact_wall_stays_whole_however_often_it_is_seen_edge_on():
    # a long wall seen at grazing angles from along it, then head-on: no cell of it is lost
    world = box_world(20.0, 8.0, extra=[[0.0, 6.04, 20.0, 6.04]])
    m = SensedMap(world.bounds)
    poses = [(x, 5.5, a) for x in (1.0, 3.0, 5.0, 7.0) for a in (0.0, -0.3)] + [(5.0, 3.0, 1.57)]
    for v in views(world, poses):
        m.observe(v)
    row = int(m.cell_of(0.5, 6.04)[0])
    c0, c1 = int(m.cell_of(2.0, 0)[1]), int(m.cell_of(8.0, 0)[1])
    assert m.hit[row, c0:c1].mean() > 0.95


def test_a_waypoint_walled_off_is_looked_for_again_only_after_the_replan_wait_while_the_targets_way_is_kept():
    # the plan's next waypoint lies in the closed room; the target is in the robot's own room
    m = SensedMap(CLOSED.bounds)
    sim = Simulator(CLOSED, CFG)
    way, asked = FindAWay(), []
    search = m.cost_to_go

    def counted(start, goal, *args, **kwargs):
        asked.append(tuple(goal))
        return search(start, goal, *args, **kwargs)

    m.cost_to_go = counted
    rulings = []
    for k in range(12):
        view = dataclasses.replace(sim.reset("t", Pose(3.0 + 0.05 * k, 3.0, 0.0)), step=k)
        m.observe(view)
        s = situation(view, (7.0, 1.0), CFG, sensed=m, waypoints=[(15.0, 3.0)], next_waypoint=0)
        rulings.append(way.rule(s))
    assert asked.count((15.0, 3.0)) == 3  # once: the window, the wider one, the whole map
    assert asked.count((7.0, 1.0)) == 1  # the target's way, made once and kept
    assert all("the target" in r.reason for r in rulings)
    way.params.replan_decisions = 12  # the wait is over: the waypoint is looked for again
    view = dataclasses.replace(sim.reset("t", Pose(3.6, 3.0, 0.0)), step=12)
    way.rule(situation(view, (7.0, 1.0), CFG, sensed=m, waypoints=[(15.0, 3.0)], next_waypoint=0))
    assert asked.count((15.0, 3.0)) == 5  # the window and the wider one (the whole map waits whole_every)
