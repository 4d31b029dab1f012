"""A target's plan through the robot's own sensed map, when it is shorter than the skeleton's
(services/arbiter/shortcut.py): taken across ground the robot has seen, never through a gap
narrower than the body, never far through ground it has not seen; off in the paper's profile."""

import math

import numpy as np

from services.advisors.sensed import SensedMap
from services.arbiter.shortcut import plan_length, sensed_plan, spaced
from services.planner.core import Plan
from shared.config import load_config

CLEARANCE = 0.45  # the 0.8 m body's radius and 5 cm


def room(seen_upto_x: float = 10.0, wall_gap: tuple[float, float] | None = None) -> SensedMap:
    """A 10 m x 10 m room whose walls the robot saw, its floor seen up to `seen_upto_x`; with
    `wall_gap`, a wall across it at x = 5 open only between those two y."""
    m = SensedMap((0.0, 0.0, 10.0, 10.0), cell_m=0.1)
    m.hit[[0, -1], :] = True
    m.hit[:, [0, -1]] = True
    cols = int(round(seen_upto_x / 0.1))
    m.seen[1:-1, 1:cols] = True
    if wall_gap is not None:
        lo, hi = (int(round(v / 0.1)) for v in wall_gap)
        m.hit[:lo, 50] = True
        m.hit[hi:, 50] = True
    return m


def detour(start, target) -> Plan:
    """A skeleton plan that goes the long way: up to the room's top and back down."""
    return Plan([(start[0], 9.0), (target[0], 9.0)], [0, 1], "visible", "score", 0.0, 3)


def test_a_target_across_a_seen_room_is_planned_straight_through_it_not_round_the_skeletons_detour():
    start, target = (2.0, 2.0), (8.0, 2.0)
    plan = sensed_plan(room(), start, target, detour(start, target), 1.0, 1.0, 3.0, CLEARANCE, 3)
    assert plan is not None and plan.start_rule == "sensed" and plan.version == 3
    assert plan.cost_m < plan_length(detour(start, target), start, target)
    assert math.dist(plan.waypoints[-1], target) <= 1.0 + 0.1  # ends where the target counts as reached
    assert all(abs(y - 2.0) < 0.2 for _, y in plan.waypoints)  # straight across
    gaps = [math.dist(a, b) for a, b in zip([start] + plan.waypoints, plan.waypoints)]
    assert max(gaps) <= 1.0 + 0.15


def test_a_doorway_narrower_than_the_body_is_no_shortcut():
    start, target = (2.0, 2.0), (8.0, 2.0)
    skeleton_plan = detour(start, target)
    narrow = room(wall_gap=(1.7, 2.4))  # 0.7 m: under the 0.8 m body
    assert sensed_plan(narrow, start, target, skeleton_plan, 1.0, 1.0, 3.0, CLEARANCE, 3) is None
    wide = room(wall_gap=(1.5, 2.6))  # 1.1 m: the body passes
    plan = sensed_plan(wide, start, target, skeleton_plan, 1.0, 1.0, 3.0, CLEARANCE, 3)
    assert plan is not None and any(abs(x - 5.0) < 0.6 and 1.5 < y < 2.6 for x, y in plan.waypoints)


def test_a_way_through_ground_the_robot_has_not_seen_is_taken_only_near_the_target():
    start = (2.0, 2.0)
    half_seen = room(seen_upto_x=5.0)
    far = (9.0, 2.0)  # 4 m of unseen floor before it
    assert sensed_plan(half_seen, start, far, detour(start, far), 1.0, 1.0, 3.0, CLEARANCE, 3) is None
    near = (6.5, 2.0)  # its last metre or so is unseen: within the 3 m tail
    assert sensed_plan(half_seen, start, near, detour(start, near), 1.0, 1.0, 3.0, CLEARANCE, 3) is not None


def test_a_skeleton_plan_no_longer_than_the_sensed_way_is_kept():
    start, target = (2.0, 2.0), (8.0, 2.0)
    far_door = room(wall_gap=(8.4, 9.6))  # the sensed way goes up to the door near the top and back
    straight = Plan([(3.0, 2.0), (7.0, 2.0)], [0, 1], "contains", "contains", 4.0, 3)
    assert sensed_plan(far_door, start, target, straight, 1.0, 1.0, 3.0, CLEARANCE, 3) is None
    assert sensed_plan(far_door, start, target, None, 1.0, 1.0, 3.0, CLEARANCE, 3) is not None  # no plan: the way


def test_waypoints_along_a_way_lie_a_spacing_apart_and_end_at_its_end():
    line = [(0.1 * k, 0.0) for k in range(36)]  # 3.5 m
    pts = spaced(line, 1.0)
    assert [round(x, 6) for x, _ in pts] == [1.0, 2.0, 3.0, 3.5]
    assert spaced([(0.0, 0.0)], 1.0) == []
    assert np.isinf(plan_length(None, (0.0, 0.0), (1.0, 1.0)))


def test_the_paper_profile_and_the_default_plan_on_the_skeleton_alone():
    # opt-in (--set navigation.sensed_route=true): measured no gain on GCWorld (docs/RESULTS.md)
    assert load_config(profile="paper").navigation.sensed_route is False
    assert load_config().navigation.sensed_route is False
    assert load_config(overrides=["navigation.sensed_route=true"]).navigation.sensed_route is True


def test_a_target_in_an_office_whose_door_faces_away_is_planned_to_the_region_outside_its_door():
    """An office (walls round x 4-7, y 3-7) in a seen 10 m room; its door is in its top wall.
    The skeleton has a region below the office, the nearest to the target as the crow flies, which
    the paper's score picks (a plan that ends at the office's back wall), and one above it, outside
    the door. With `plan_ends: sensed` the plan does not end below the office: from there the way
    in runs round it. It ends where the way to the door is cheapest: outside the door, or the
    start's own region, whose way up the office's side to the door costs about as much."""
    from services.arbiter.tasks import Navigator
    from shared.messages import EdgeMsg, RegionMsg, SkeletonUpdate

    sensed = room()
    x = lambda v: int(round(v / 0.1))  # noqa: E731
    sensed.hit[x(3.0), x(4.0):x(7.0) + 1] = True  # bottom wall
    sensed.hit[x(3.0):x(7.0) + 1, x(4.0)] = True  # left
    sensed.hit[x(3.0):x(7.0) + 1, x(7.0)] = True  # right
    sensed.hit[x(7.0), x(4.0):x(5.0)] = True  # top, open between x = 5 and 6.2
    sensed.hit[x(7.0), x(6.2):x(7.0) + 1] = True
    regions = [RegionMsg(1.5, 1.5, 1.0), RegionMsg(5.5, 1.5, 1.0), RegionMsg(5.5, 8.5, 1.0), RegionMsg(1.5, 8.5, 1.0)]
    edges = [EdgeMsg(0, 1, 2.0, 2.5, 1.5, 4.5, 1.5), EdgeMsg(0, 3, 5.0, 1.5, 2.5, 1.5, 7.5),
             EdgeMsg(3, 2, 2.0, 2.5, 8.5, 4.5, 8.5)]
    skeleton = SkeletonUpdate("t", 1, 0, 0.0, regions, edges, True)
    start, target = (1.5, 1.5), (5.5, 4.0)

    def plan_of(config):
        nav = Navigator(config, lambda *a: None, skeleton=skeleton, sensed=sensed)
        nav.planner.update(nav.skeleton_update())  # as a target's beginning hands it over
        return nav._plan(start, target)

    by_rules = plan_of(load_config(overrides=["navigation.plan_ends=rules"]))
    assert by_rules.regions == [0, 1] and by_rules.target_rule == "score"
    plan = plan_of(load_config())
    assert plan.regions[-1] in (0, 2) and plan.target_rule == "sensed"
    assert load_config(profile="paper").navigation.plan_ends == "rules"
