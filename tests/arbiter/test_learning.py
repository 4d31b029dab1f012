"""The spatial model learned in travel: exits, doors, trails, conveyors and merged regions, each
kernel against a slow exact reference, each piece in a situation the robot meets."""

import math

import numpy as np
import pytest

from services.arbiter.learning import (TargetPath, clean_trail, conveyor_counts, doors_of, exits_of_path,
                                       learn_model, merge_regions, sees, segment_cells)
from services.explorer.skeleton import Region
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import SpatialModelUpdate, decode, encode
from shared.messages import MessageError, Pose
from shared.spatial import Exit, SpatialModel, Trail
from worlds.model import StartPose, World


# -- exits and doors --------------------------------------------------------------------------------

ROOM, HALL = Region(2.0, 2.0, 1.5), Region(6.0, 2.0, 1.0)


def test_a_path_out_of_a_room_leaves_an_exit_linked_to_the_hallway():
    path = np.array([[2.0, 2.0], [3.0, 2.0], [4.0, 2.0], [5.5, 2.0], [6.0, 2.0]])
    (e,) = exits_of_path(path, [ROOM, HALL])
    assert (e.region, e.to) == (0, 1)
    assert (e.x, e.y) == pytest.approx((3.5, 2.0))  # on the room's circle


def test_a_path_that_ends_outside_every_region_leaves_an_exit_to_nowhere():
    (e,) = exits_of_path(np.array([[2.0, 2.0], [2.0, 5.0]]), [ROOM, HALL])
    assert (e.region, e.to) == (0, -1) and (e.x, e.y) == pytest.approx((2.0, 3.5))


def test_stepping_out_of_a_room_and_back_in_is_no_exit():
    assert exits_of_path(np.array([[2.0, 2.0], [2.0, 4.0], [2.2, 2.0]]), [ROOM, HALL]) == []


def test_a_path_that_ends_in_the_room_it_started_in_is_no_exit():
    assert exits_of_path(np.array([[2.0, 2.0], [2.5, 2.2]]), [ROOM]) == []


def _exit_at(region: Region, k: int, angle: float, to: int = 1) -> Exit:
    return Exit(region.x + region.radius * math.cos(angle), region.y + region.radius * math.sin(angle), k, to)


def test_two_exits_side_by_side_make_one_door():
    room = Region(0.0, 0.0, 2.0)
    exits = [_exit_at(room, 0, 0.0), _exit_at(room, 0, 0.3)]  # 0.6 m apart along the circle
    (d,) = doors_of(exits, [room], gap_m=1.0)
    assert d.exits == (0, 1) and d.width_m == pytest.approx(0.6)
    assert math.atan2(d.y, d.x) == pytest.approx(0.15) and math.hypot(d.x, d.y) == pytest.approx(2.0)


def test_exits_on_opposite_sides_of_a_room_are_two_doors():
    room = Region(0.0, 0.0, 2.0)
    doors = doors_of([_exit_at(room, 0, 0.0), _exit_at(room, 0, math.pi)], [room], gap_m=1.0)
    assert sorted(d.exits for d in doors) == [(0,), (1,)] and all(d.width_m == 0 for d in doors)


def test_a_door_across_the_angle_where_the_circle_wraps_is_still_one_door():
    room = Region(0.0, 0.0, 2.0)
    exits = [_exit_at(room, 0, math.pi - 0.1), _exit_at(room, 0, -math.pi + 0.1), _exit_at(room, 0, 0.0)]
    doors = sorted(doors_of(exits, [room], gap_m=1.0), key=lambda d: d.exits)
    assert [d.exits for d in doors] == [(0, 1), (2,)]
    assert doors[0].width_m == pytest.approx(0.4) and doors[0].x == pytest.approx(-2.0)


# -- trails: visibility and cleaning ----------------------------------------------------------------

def _sees_reference(origin, theta, ranges, angle_min, inc, points, half, margin=0.0):
    """Beam by beam: every beam within the body's angle of the bearing reaches d + margin."""
    out = []
    for px, py in points:
        d = math.hypot(px - origin[0], py - origin[1])
        if d <= half:
            out.append(True)
            continue
        b = math.atan2(py - origin[1], px - origin[0]) - theta
        b = (b + math.pi) % (2 * math.pi) - math.pi
        cone = math.atan2(half, d)
        centre = round((b - angle_min) / inc)
        if not 0 <= centre < len(ranges):
            out.append(False)
            continue
        beams = [k for k in range(len(ranges)) if b - cone - 1e-9 * inc <= angle_min + k * inc <= b + cone + 1e-9 * inc]
        if not beams:
            beams = [min(max(math.ceil((b - cone - angle_min) / inc - 1e-9), 0), len(ranges) - 1)]
        out.append(all(ranges[k] >= d + margin for k in beams))
    return np.array(out)


def test_visibility_matches_the_beam_by_beam_reference():
    rng = np.random.default_rng(3)
    ranges = rng.uniform(0.5, 8.0, 221).astype(np.float32)
    pts = rng.uniform(-6, 6, (300, 2))
    fast = sees(np.array([0.5, -0.2]), 0.7, ranges, -1.9, 3.8 / 220, pts, 0.4, 0.05)
    slow = _sees_reference((0.5, -0.2), 0.7, ranges, -1.9, 3.8 / 220, pts, 0.4, 0.05)
    assert (fast == slow).all()


def _l_world() -> World:
    """An L-shaped hallway, 2 m wide: along x from (0, 0) to (10, 2), then up from (8, 2) to (10, 10)."""
    segs = [[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 8, 10], [8, 10, 8, 2], [8, 2, 0, 2], [0, 2, 0, 0]]
    return World("L", np.array(segs, dtype=float), StartPose(1.0, 1.0, 0.0), (-1.0, -1.0, 11.0, 11.0))


def _travel(world: World, poses, cfg: Config) -> TargetPath:
    sim = Simulator(world, cfg)
    views = [sim.reset("t", p) for p in poses]
    v0 = views[0]
    return TargetPath((9.0, 9.0), np.array([[p.x, p.y] for p in poses]), np.array([p.theta for p in poses]),
                      np.stack([v.ranges_array() for v in views]), v0.angle_min, v0.angle_increment)


def test_a_trail_around_a_corner_keeps_the_corner_marker():
    cfg = Config()
    poses = [Pose(1.0 + 0.5 * k, 1.0, 0.0) for k in range(17)] + [Pose(9.0, 1.0 + 0.5 * k, math.pi / 2)
                                                                    for k in range(1, 17)]
    trail = clean_trail(_travel(_l_world(), poses, cfg), cfg.robot.radius_m)
    xs = [m for m in trail.markers]
    assert xs[0] == (1.0, 1.0) and xs[-1] == (9.0, 9.0)
    assert any(abs(x - 9.0) < 0.6 and abs(y - 1.0) < 0.6 for x, y in xs[1:-1])  # the corner stays
    assert len(xs) <= 5  # the straight legs collapse


def test_a_trail_down_a_straight_hallway_is_its_two_ends():
    cfg = Config()
    poses = [Pose(1.0 + 0.5 * k, 1.0, 0.0) for k in range(15)]
    trail = clean_trail(_travel(_l_world(), poses, cfg), cfg.robot.radius_m)
    assert trail.markers == ((1.0, 1.0), (8.0, 1.0))


def test_a_robot_turning_on_the_spot_leaves_one_marker_there():
    cfg = Config()
    poses = [Pose(1.0, 1.0, 0.0), Pose(1.0, 1.0, 0.5), Pose(3.0, 1.0, 0.5)]
    assert clean_trail(_travel(_l_world(), poses, cfg), cfg.robot.radius_m).markers == ((1.0, 1.0), (3.0, 1.0))


# -- conveyors --------------------------------------------------------------------------------------

def _cells_reference(a, b, x0, y0, cell):
    """Every cell whose box the segment's interior meets (Liang-Barsky against each box)."""
    out = set()
    for (ax, ay), (bx, by) in zip(a, b):
        for i in range(-2, 12):
            for j in range(-2, 12):
                lo, hi = 0.0, 1.0
                ok = True
                for p, q in ((-(bx - ax), ax - (x0 + i * cell)), (bx - ax, x0 + (i + 1) * cell - ax),
                             (-(by - ay), ay - (y0 + j * cell)), (by - ay, y0 + (j + 1) * cell - ay)):
                    if p == 0:
                        ok &= q >= 0
                    elif p < 0:
                        lo = max(lo, q / p)
                    else:
                        hi = min(hi, q / p)
                if ok and hi - lo > 1e-9:
                    out.add((i, j))
    return out


def test_cells_a_polyline_passes_match_the_box_by_box_reference():
    rng = np.random.default_rng(5)
    pts = rng.uniform(0.1, 15.0, (40, 2))
    fast = {tuple(c) for c in segment_cells(pts[:-1], pts[1:], 0.0, 0.0, 2.0).tolist()}
    assert fast == _cells_reference(pts[:-1], pts[1:], 0.0, 0.0, 2.0)


def test_a_hallway_crossed_by_three_trails_counts_three():
    trails = [Trail((9.0, 1.0), ((0.5, 1.0), (9.5, 1.0))), Trail((0.5, 1.2), ((9.5, 1.2), (0.5, 1.2))),
              Trail((5.0, 9.0), ((5.0, 0.5), (5.0, 9.5)))]
    counts = conveyor_counts(trails, 0.0, 0.0, 5, 5, 2.0)
    assert counts[2, 0] == 3  # the cell where all three cross
    assert counts[0, 0] == 2 and counts[2, 4] == 1 and counts[0, 4] == 0


def test_a_trail_that_doubles_back_through_a_cell_counts_it_once():
    counts = conveyor_counts([Trail((0.0, 0.0), ((0.5, 1.0), (3.5, 1.0), (0.5, 1.1)))], 0.0, 0.0, 3, 3, 2.0)
    assert counts[0, 0] == 1 and counts[1, 0] == 1 and counts.sum() == 2


def test_a_target_wandered_for_750_actions_without_reaching_it_lays_no_conveyor_when_only_reached_ones_count():
    reached = Trail((9.0, 1.0), ((0.5, 1.0), (9.2, 1.0)))  # ended 0.2 m from its target
    wander = Trail((9.0, 9.0), ((0.5, 1.2), (5.0, 1.2), (5.0, 5.0), (1.0, 5.0)))  # ended 8.5 m from it
    every = learn_model(2, [], [], [reached, wander], (0.0, 0.0, 10.0, 10.0), 1.0, 2.0)
    only = learn_model(2, [], [], [reached, wander], (0.0, 0.0, 10.0, 10.0), 1.0, 2.0, conveyors_reached_within_m=1.0)
    assert every.conveyors.counts[0, 0] == 2 and every.conveyors.counts[2, 2] == 1
    assert only.conveyors.counts[0, 0] == 1 and only.conveyors.counts[2, 2] == 0  # the wander left no conveyor
    assert only.trails == every.trails  # Trailer still follows both


# -- merged regions ---------------------------------------------------------------------------------

def test_overlapping_regions_merge_into_the_larger_and_apart_ones_stay():
    regions = [Region(0.0, 0.0, 1.0), Region(1.5, 0.0, 0.8), Region(5.0, 0.0, 1.0), Region(2.5, 0.0, 1.2)]
    assert merge_regions(regions) == [regions[2], regions[3]]  # 0, 1 and 3 chain into one; 3 is largest


def test_regions_the_skeleton_grew_never_overlap_so_nothing_merges_by_default():
    regions = [Region(0.0, 0.0, 1.0), Region(2.0, 0.0, 1.0), Region(0.0, 3.0, 0.5)]  # 0 and 1 touch
    assert merge_regions(regions) == regions
    assert merge_regions(regions, within_m=0.1) == [regions[0], regions[2]]


def test_a_hallway_walked_end_to_end_leaves_a_few_large_circles_when_travel_regions_replace():
    from services.explorer.skeleton import grow_regions, replace_regions

    # a 3 m wide hallway walked down its middle, a decision point every 0.8 m, 1.5 m from each wall
    walk = np.array([[0.5 + 0.8 * k, 1.5, 1.5] for k in range(20)])
    grown = grow_regions([], walk, 0, 0.5, 6.0)
    replaced = replace_regions([], walk, 0.5, 6.0)
    assert len(grown) == 10 and len(replaced) == 5  # small circles squeezed into every gap, vs whole ones only
    gaps = [math.dist((a.x, a.y), (b.x, b.y)) - a.radius - b.radius for a, b in zip(replaced, replaced[1:])]
    assert all(r.radius == 1.5 for r in replaced) and all(g >= 0 for g in gaps)
    # a roomier point (a junction, 2.5 m clear) replaces the smaller circles it overlaps ...
    junction = replace_regions(replaced, np.array([[4.1, 1.5, 2.5]]), 0.5, 6.0)
    assert [(r.x, r.radius) for r in junction] == [(replaced[3].x, 1.5), (replaced[4].x, 1.5), (4.1, 2.5)]
    # ... but never one an exploration made: the circle that would overlap it is dropped
    explored = [Region(4.0, 1.5, 1.0, passage=2)]
    assert replace_regions(explored, np.array([[4.1, 1.5, 2.5]]), 0.5, 6.0) == explored


# -- the whole model and its message ----------------------------------------------------------------

def test_the_model_goes_on_the_bus_and_comes_back_the_same():
    path = np.array([[2.0, 2.0], [3.0, 2.0], [5.5, 2.0], [6.0, 2.0], [6.0, 5.0]])
    trail = Trail((6.0, 5.0), ((2.0, 2.0), (6.0, 2.0), (6.0, 5.0)))
    model = learn_model(1, [ROOM, HALL], [path], [trail], (0.0, 0.0, 10.0, 8.0), 1.0, 2.0, skeleton_version=4)
    assert [(e.region, e.to) for e in model.exits] == [(0, 1), (1, -1)]
    back = SpatialModel.from_message(decode(encode(model.to_message("r")), SpatialModelUpdate))
    assert back.exits == model.exits and back.doors == model.doors and back.trails == model.trails
    assert (back.conveyors.counts == model.conveyors.counts).all() and back.skeleton_version == 4
    assert model.summary()["conveyor_cells"] == int((model.conveyors.counts > 0).sum())


def test_a_model_whose_door_names_another_regions_exit_is_refused():
    model = SpatialModel(1, [Exit(1.0, 1.0, 0, 1), Exit(3.0, 1.0, 1, -1)])
    msg = model.to_message("r")
    from shared.messages import DoorMsg
    import dataclasses
    bad = dataclasses.replace(msg, doors=[DoorMsg(0, 1.0, 1.0, 0.0, [1])])
    with pytest.raises(MessageError, match="doors"):
        decode(encode(bad), SpatialModelUpdate)


def test_a_regions_exits_and_doors_follow_the_model_as_travel_adds_to_it_or_replaces_its_lists():
    from shared.spatial import Door

    model = SpatialModel(1, [Exit(1.0, 1.0, 0, 1), Exit(3.0, 1.0, 1, -1), Exit(1.5, 0.5, 0, 2)],
                         [Door(0, 1.2, 0.8, 0.9, (0, 2))])
    assert model.exits_of(0) == [model.exits[0], model.exits[2]] and model.leads_to(0) == {1, 2}
    assert model.leads_to(1) == set() and model.doors_of(0) == model.doors and model.doors_of(1) == []
    assert not model.dead_end(0) and model.dead_end(1)  # 1 was left only toward no region known
    model.exits.append(Exit(3.5, 1.0, 1, 0))  # the next targets' ways out of region 1
    assert model.leads_to(1) == {0} and model.dead_end(1)
    model.exits.append(Exit(3.0, 1.5, 1, 2))
    assert model.leads_to(1) == {0, 2} and not model.dead_end(1)
    model.exits = [Exit(1.0, 1.0, 0, 1)]  # a new model's lists
    model.doors = []
    assert model.exits_of(1) == [] and model.leads_to(0) == {1} and model.doors_of(0) == []
    model.exits_of(0).clear()  # an answer is the caller's own list
    assert model.exits_of(0) == [Exit(1.0, 1.0, 0, 1)]
