"""The advisors under a real laser's faults: range noise at a doorway barely wider than the
body, a lone spurious short beam ahead, a sector of dropouts in front of a wall."""

import copy
import dataclasses
import math

import numpy as np

from services.advisors.panel import situation as situation_of
from services.advisors.registry import advisor_class
from services.advisors.sensed import SensedMap
from services.arbiter.run import run_task
from services.simulator.core import Simulator
from shared.config import Config, apply_overrides
from shared.messages import Action, Pose
from shared.perception import free_distance
from tests.helpers.simulation import box_world

CFG = Config()
BODY = CFG.robot.body_width_m
# two rooms 6 x 6 m, the wall between them at x = 6 with a doorway 5 cm wider than the body
DOOR = (3.0 - (BODY + 0.05) / 2, 3.0 + (BODY + 0.05) / 2)
NARROW_DOOR = box_world(12.0, 6.0, extra=[[6.0, 0.0, 6.0, DOOR[0]], [6.0, DOOR[1], 6.0, 6.0]])
HALLWAY = box_world(30.0, 3.0)
WALL_AHEAD = box_world(20.0, 20.0, extra=[[8.0, 5.0, 8.0, 15.0]])  # a wall 5 m ahead of (3, 10)
F = [Action("forward", k) for k in range(6)]


def view_with(world, pose, change=None, step=0, config=CFG):
    """The exact view from `pose`, its ranges changed by `change(ranges)` (in place)."""
    v = Simulator(world, config).reset("t", Pose(*pose))
    r = v.ranges_array().copy()
    if change is not None:
        change(r)
    return dataclasses.replace(v, ranges=r.astype("<f4").tobytes(), step=step)


def test_a_doorway_5_cm_wider_than_the_body_is_still_passed_with_3_cm_range_noise():
    cfg = apply_overrides(Config(), ["laser.range_noise_m=0.03"])
    result = run_task(NARROW_DOOR, cfg, [(9.5, 4.5)], seed=1, ablation=True)
    assert result["targets_reached"] == 1, result["per_target"][0].get("reason")


def test_a_single_spurious_short_beam_does_not_veto_a_clear_move():
    def spurious(r):
        r[len(r) // 2] = 0.3  # one beam straight ahead reads 0.3 m: nothing is there

    s = situation_of(view_with(HALLWAY, (2.0, 1.5, 0.0), spurious), (25.0, 1.5), CFG)
    assert not advisor_class("AvoidObstacles")().rule(s).vetoes & set(F)
    assert all(not o.blocked for a, o in zip(s.actions, s.outcomes) if a.kind == "forward")
    assert free_distance(s.view, CFG.robot.radius_m) > 3.2
    near = situation_of(view_with(HALLWAY, (2.0, 1.5, 0.0), spurious), (6.0, 1.5), CFG)
    assert advisor_class("Victory")().rule(near).mandate == F[5]  # the target 4 m ahead is still in sight


def test_a_single_spurious_short_beam_under_range_noise_does_not_veto_a_clear_move():
    rng = np.random.default_rng(4)

    def noisy_and_spurious(r):
        r += 0.03 * rng.standard_normal(len(r))
        r[len(r) // 2] = 0.3

    s = situation_of(view_with(HALLWAY, (2.0, 1.5, 0.0), noisy_and_spurious), (25.0, 1.5), CFG)
    assert not advisor_class("AvoidObstacles")().rule(s).vetoes & set(F)


def test_a_dropout_sector_does_not_read_as_free_space_through_a_wall():
    # the wall 5 m ahead; a sector of 60 beams (20 degrees, 1.8 m of wall) returns nothing
    def dropout(r):
        mid = len(r) // 2
        r[mid - 30:mid + 30] = CFG.laser.range_max_m

    m = SensedMap(WALL_AHEAD.bounds)
    m.observe(view_with(WALL_AHEAD, (3.0, 10.0, 0.0), dropout, step=0))
    behind = [m.cell_of(x, 10.0) for x in (8.5, 9.0, 11.0)]
    assert not any(m.seen[int(r), int(c)] for r, c in behind)  # nothing seen through the wall
    # the wall seen whole once, then the dropouts again and again: the wall stays
    m.observe(view_with(WALL_AHEAD, (3.0, 10.0, 0.0), step=1))
    for k in range(2, 40):
        m.observe(view_with(WALL_AHEAD, (3.0, 10.0, 0.0), dropout, step=k))
    r, c = (int(v) for v in m.cell_of(8.0, 10.0))
    assert m.hit[r, c - 1:c + 1].any()  # the wall's cell (x = 8 lies on a cell border)
    route = m.route((3.0, 10.0), (12.0, 10.0), 0.5)
    assert route is None or all(abs(y - 10.0) > 5.0 - 0.3 for x, y in route if 7.5 < x < 8.5)
    # a sector narrower than the body (8 beams, 0.23 m of wall) does not open a way for the body either
    def narrow(r):
        r[len(r) // 2 - 4:len(r) // 2 + 4] = CFG.laser.range_max_m

    s = situation_of(view_with(WALL_AHEAD, (3.0, 10.0, 0.0), narrow), (12.0, 10.0), CFG)
    assert free_distance(s.view, CFG.robot.radius_m) < 5.0 - 0.35  # the body still stops at the wall


def test_range_noise_on_a_wall_does_not_narrow_the_way_beside_it():
    # a hallway 1.0 m wide seen over many views under 3 cm noise: the cells along its middle
    # stay clear of what is believed occupied (a single-hit map fills them with noise)
    world = box_world(20.0, 1.0)
    cfg = apply_overrides(Config(), ["laser.range_noise_m=0.03"])
    sim = Simulator(world, cfg)
    m = SensedMap(world.bounds)
    view = sim.reset("t", Pose(2.0, 0.5, 0.0), seed=3)
    for k in range(60):
        m.observe(view)
        view = sim.act(view.step, Action("left" if k % 2 else "right", 0))
    r0, c0 = (int(v) for v in m.cell_of(3.0, 0.0))
    r1, c1 = (int(v) for v in m.cell_of(8.0, 1.0))
    occupied_rows = np.flatnonzero(m.hit[r0:r1 + 1, c0:c1].mean(axis=1) > 0.2)
    assert len(occupied_rows) <= 2, occupied_rows  # the two wall rows, no more
    assert m.route((2.0, 0.5), (9.0, 0.5), 0.3) is not None


def test_a_wedged_robot_moves_into_the_room_it_turned_toward_though_the_next_view_shows_none():
    # pressed against the end wall of a room; Unwedge turns toward the most room; the next view,
    # its noise unkind, shows a jamb's points across the way (it did not a view earlier)
    room = box_world(10.0, 10.0)
    still = [(9.55, 5.0)] * 11
    unwedge = advisor_class("Unwedge")()
    first = situation_of(view_with(room, (9.55, 5.0, 0.0), step=30), (1.0, 5.0), CFG, recent=still, step_in_task=20)
    turn = unwedge.rule(first).mandate
    assert turn is not None and turn.kind in ("left", "right")
    heading = (1.0 if turn.kind == "left" else -1.0) * CFG.actions.rotate_rad[turn.size]

    def flicker(r):
        mid = len(r) // 2
        r[mid - 40:mid + 40] = 0.45  # 80 beams: no median outvotes them

    after = situation_of(view_with(room, (9.55, 5.0, heading), flicker, step=31), (1.0, 5.0), CFG, recent=still,
                         step_in_task=21, previous=turn)
    move = unwedge.rule(after).mandate
    assert move is not None and move.kind == "forward"



# an office 3 x 4 m above a hallway 2 m wide; its door, at its left corner as GCWorld's office
# doors are (x 63.79-64.626, y 18.88), is 0.836 m wide: 3.6 cm more than the body
OFFICE_DOOR = BODY + 0.036
OFFICE = box_world(12.0, 6.0, extra=[[0.0, 2.0, 4.0, 2.0], [4.0 + OFFICE_DOOR, 2.0, 12.0, 2.0],
                                      [4.0, 2.0, 4.0, 6.0], [7.0, 2.0, 7.0, 6.0]])


def test_an_office_door_3_6_cm_wider_than_the_body_reads_open_under_range_noise():
    # the nearest of the jamb's many noisy points narrows the door by about two stds of a
    # median-of-five range: read through the raw disc it shut, and on GCWorld (list 1, seed 1,
    # SemaFORR-A, 3 cm + 0.5%/m) a robot that had got into such an office stayed in it for 16 targets
    cfg = apply_overrides(Config(), ["laser.range_noise_m=0.03", "laser.range_noise_per_m=0.005"])
    sim = Simulator(OFFICE, cfg)
    centre = 4.0 + OFFICE_DOOR / 2
    view = sim.reset("t", Pose(centre, 2.8, -math.pi / 2), seed=5)
    exact = Simulator(OFFICE, CFG).reset("t", Pose(centre, 2.8, -math.pi / 2))
    assert free_distance(exact, CFG.robot.radius_m) > 2.0  # through the door to the hallway's far wall
    through = 0
    for k in range(20):
        through += free_distance(view, CFG.robot.radius_m) > 2.0
        view = sim.act(view.step, Action("pause", 0))
    assert through >= 18


def test_find_a_way_goes_on_along_its_turn_when_turn_noise_left_the_heading_a_little_off():
    # FindAWay turns toward the doorway; the turn lands 0.03 rad off the heading it asked for
    # (turn noise): the next decision goes on along it, not a 5-degree correction
    world = box_world(20.0, 6.0, extra=[[10.0, 0.0, 10.0, 2.4], [10.0, 3.6, 10.0, 6.0]])
    m = SensedMap(world.bounds)
    sim = Simulator(world, CFG)
    view = sim.reset("t", Pose(7.0, 1.0, 0.0))
    m.observe(view)
    way = advisor_class("FindAWay")()
    s = situation_of(view, (15.0, 1.0), CFG, sensed=m)
    turn = way.rule(s).mandate
    assert turn is not None and turn.kind == "left"
    for off in (-0.03, 0.03):
        w = copy.deepcopy(way)
        heading = CFG.actions.rotate_rad[turn.size] + off
        turned = dataclasses.replace(Simulator(world, CFG).reset("t", Pose(7.0, 1.0, heading)), step=view.step + 1)
        m2 = copy.deepcopy(m)
        m2.observe(turned)
        ruling = w.rule(situation_of(turned, (15.0, 1.0), CFG, sensed=m2, previous=turn))
        assert ruling.mandate is not None and ruling.mandate.kind == "forward", ruling.reason
