"""IV's 'visible' end with the authors' region visibility (`planner.region_visibility: views`):
every view taken inside a region, folded into 360 one-degree bins around its centre."""

import math
from dataclasses import replace

import numpy as np
import pytest

from services.explorer.skeleton import Region
from services.explorer.visibility import (BINS, ProfileLayout, RegionProfiles, bin_of, fold, fold_reference,
                                          sees)
from services.planner.core import SkeletonPlanner
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import Pose, RegionMsg, SkeletonUpdate
from tests.helpers.simulation import box_world


def test_a_profile_keeps_in_each_bin_the_farthest_end_point_as_the_slow_form_does():
    rng = np.random.default_rng(4)
    poses = np.column_stack([rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7), rng.uniform(-4, 4, 7)])
    ranges = rng.uniform(0.05, 30.0, (7, 41))
    ranges[0, 3], ranges[1, 5], ranges[2, 7] = np.inf, np.nan, 0.0  # dropouts and a zero are no end points
    fast, slow = np.zeros(BINS, np.float32), np.zeros(BINS, np.float32)
    fold(fast, 0.3, -0.2, poses, ranges, -1.9, 0.09, 25.0)
    fold_reference(slow, 0.3, -0.2, poses, ranges, -1.9, 0.09, 25.0)
    assert np.allclose(fast, slow, atol=1e-5) and fast.max() <= 25.0 and np.count_nonzero(fast) > 20


def test_a_bearing_lands_in_the_bin_around_it_and_wraps_at_the_back():
    assert int(bin_of(-math.pi)) == 0 and int(bin_of(math.pi)) == 0  # the bin behind, from both sides
    assert int(bin_of(0.0)) == 180 and int(bin_of(math.radians(90.4))) == 270
    p = np.zeros(BINS, np.float32)
    p[2] = 5.0  # facing -pi + 2 degrees
    assert sees(p, 5.0, math.pi - math.radians(0.2)) and not sees(p, 5.1, -math.pi)
    assert not sees(p, 1.0, -math.pi + math.radians(5))  # five bins around the bearing, no more


def test_the_planners_test_of_every_regions_profile_at_once_says_what_the_rule_says_for_each():
    from services.planner.core import SkeletonModel

    rng = np.random.default_rng(9)
    profiles = rng.uniform(0.0, 12.0, (6, BINS)).astype(np.float32)
    profiles[:, rng.integers(0, BINS, 200)] = 0.0  # bins nothing was seen in
    centres = rng.uniform(0.0, 10.0, (6, 2))
    regions = [RegionMsg(float(x), float(y), 0.5, 1, 0.0, p.astype("<f4").tobytes(), k)
               for k, ((x, y), p) in enumerate(zip(centres, profiles))]
    lay = ProfileLayout(25.0)
    model = SkeletonModel.from_update(SkeletonUpdate("t", 1, 0, 0.0, regions, [], True, lay.angle_min,
                                                     lay.angle_increment, 25.0))
    for p in rng.uniform(-5.0, 15.0, (300, 2)):
        d = np.hypot(p[0] - centres[:, 0], p[1] - centres[:, 1])
        bearing = np.arctan2(p[1] - centres[:, 1], p[0] - centres[:, 0])
        slow = [k for k in range(6) if sees(profiles[k], float(d[k]), float(bearing[k]))]
        assert model.seeing(tuple(p), rule="views") == slow


def hallway_and_room():
    """A hallway (y 0-3) under a room (y 3-8), joined by a door from x = 13.5 to 16.5."""
    return box_world(20.0, 8.0, extra=[[0.0, 3.0, 13.5, 3.0], [16.5, 3.0, 20.0, 3.0]])


def test_a_room_seen_through_its_door_from_the_edge_of_a_hallway_region_is_a_visible_end_with_every_view():
    """The region's centre (12, 1.5) sees only the hallway's ceiling wall toward the room's
    target (15, 6); the robot, standing at the region's eastern edge, looked up through the door.
    With the one view at the centre the target's end is chosen by score; with every view of the
    region folded into its profile the region sees the target, as the authors' code would say."""
    cfg = Config()
    sim = Simulator(hallway_and_room(), cfg)
    centre = sim.reset("t", Pose(12.0, 1.5, math.atan2(4.5, 3.0)))
    edge = sim.reset("t", Pose(13.3, 1.5, math.atan2(4.5, 1.7)))
    layout = (cfg.laser.angle_min_rad, cfg.laser.angle_increment_rad)
    region = Region(12.0, 1.5, 1.4, 1, step=7)

    def planner(regions, angle, rule):
        p = SkeletonPlanner(replace(cfg.planner, region_visibility=rule))
        p.update(SkeletonUpdate("t", 1, 0, 0.0, regions, [], True, *angle, 25.0))
        return p

    one = planner([RegionMsg(12.0, 1.5, 1.4, 1, centre.pose.theta, centre.ranges, 7)], layout, "centre")
    assert one.endpoint((15.0, 6.0)) == (0, "score")
    profiles = RegionProfiles()
    poses = np.array([[v.pose.x, v.pose.y, v.pose.theta] for v in (centre, edge)])
    profiles.fold_views([region], poses, np.stack([v.ranges_array() for v in (centre, edge)]), centre)
    theta, profile = profiles.view(7)
    msg = RegionMsg(12.0, 1.5, 1.4, 1, theta, profile.astype("<f4").tobytes(), 7)
    lay = ProfileLayout(25.0)
    every = planner([msg], (lay.angle_min, lay.angle_increment), "views")
    assert every.endpoint((15.0, 6.0)) == (0, "visible")
    # only what was seen: a point beyond the room's back wall is not
    assert every.model.seeing((15.0, 9.5), rule="views") == []
    # and the centre's view alone, as a profile, does not see the target either
    alone = RegionProfiles()
    alone.fold_views([region], poses[:1], centre.ranges_array()[None, :], centre)
    msg = RegionMsg(12.0, 1.5, 1.4, 1, 0.0, alone.view(7)[1].astype("<f4").tobytes(), 7)
    assert planner([msg], (lay.angle_min, lay.angle_increment), "views").endpoint((15.0, 6.0))[1] == "score"


def test_a_view_outside_a_region_adds_nothing_to_it_and_a_replaced_region_passes_its_profile_on():
    cfg = Config()
    sim = Simulator(hallway_and_room(), cfg)
    v = sim.reset("t", Pose(5.0, 1.5, 0.0))
    small, far = Region(5.0, 1.5, 0.5, 0, step=1), Region(18.0, 1.5, 0.5, 0, step=2)
    profiles = RegionProfiles()
    profiles.fold_views([small, far], np.array([[5.0, 1.5, 0.0]]), v.ranges_array()[None, :], v)
    assert set(profiles.of) == {1}
    seen = profiles.of[1].copy()
    big = Region(5.3, 1.5, 1.2, 0, step=3)  # a travel circle that replaced the small one (overlapping it)
    profiles.keep([small, far], [big, far])
    assert set(profiles.of) == {3} and np.array_equal(profiles.of[3], seen)


def test_the_navigator_sends_each_regions_profile_as_its_view_in_the_profiles_layout():
    """SemaFORR-A on a hallway: after its first target the regions it learned from travel carry
    360-bin profiles (heading 0, from -pi by one degree), which the planner reads with the authors' rule."""
    from services.arbiter.run import explore, travel, wire_travel
    from worlds import load_world, task_targets

    cfg = Config()
    cfg = replace(cfg, planner=replace(cfg.planner, region_visibility="views"))
    world = load_world("corridor", cfg.robot.radius_m, cfg.sim.start)
    targets = task_targets(world, "task-1", cfg.navigation)[:2]
    ex = explore(world, cfg, 0, True, "run")
    sim, panel, nav = wire_travel(world, cfg, ex, 0, "run")
    travel(world, cfg, nav, ex.view, targets, lambda v, a: sim.act(v.step, a), ex.explore, 0.0, 0, True)
    msg = nav.skeleton_update()
    assert msg.regions and msg.angle_min == pytest.approx(-math.pi)
    assert msg.angle_increment == pytest.approx(2 * math.pi / BINS)
    with_profile = [r for r in msg.regions if r.ranges]
    assert len(with_profile) == len(msg.regions)
    assert all(len(r.ranges) == 4 * BINS and r.theta == 0.0 for r in with_profile)
    assert max(np.frombuffer(r.ranges, "<f4").max() for r in with_profile) > 2.0


def test_the_explorer_sends_each_regions_profile_from_every_decision_point_inside_it():
    from services.arbiter.run import explore
    from worlds import load_world

    cfg = Config()
    cfg = replace(cfg, planner=replace(cfg.planner, region_visibility="views"),
                  explorer=replace(cfg.explorer, minutes=2.0))
    world = load_world("corridor", cfg.robot.radius_m, cfg.sim.start)
    final = explore(world, cfg, 0, False, "run").final
    assert final.regions and final.angle_increment == pytest.approx(2 * math.pi / BINS)
    profiles = [np.frombuffer(r.ranges, "<f4") for r in final.regions]
    assert all(len(p) == BINS for p in profiles)
    # a profile gathers what the views around its centre saw: more of the circle than one 220-degree view
    assert max(np.count_nonzero(p) for p in profiles) > 220
