"""IV: the skeleton planner's endpoint rules, its waypoints, and the grid baseline."""

import math

import networkx as nx
import numpy as np
import pytest

from services.planner.core import SkeletonPlanner
from services.planner.grid import GridPlanner
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import EdgeMsg, Pose, RegionMsg, SkeletonUpdate
from tests.helpers.simulation import box_world
from worlds.model import StartPose, World


def chain(n=4, spacing=3.0, radius=1.0, version=1, extra_edges=(), views=None, angle=(0.0, 0.0)):
    """Regions in a row along y = 1.5, joined one to the next."""
    regions = [RegionMsg(1.5 + k * spacing, 1.5, radius, 1, *(views[k] if views else (0.0, b""))) for k in range(n)]
    edges = [EdgeMsg(k, k + 1, spacing - 2 * radius, 1.5 + k * spacing + radius, 1.5,
                     1.5 + (k + 1) * spacing - radius, 1.5) for k in range(n - 1)]
    edges += list(extra_edges)
    return SkeletonUpdate("t", version, 0, 0.0, regions, edges, True, angle[0], angle[1], 25.0)


def planner(msg) -> SkeletonPlanner:
    p = SkeletonPlanner(Config().planner)
    p.update(msg)
    return p


def test_the_region_containing_the_target_is_the_plans_end():
    p = planner(chain())
    plan = p.plan((1.6, 1.4), (7.9, 1.7))
    assert plan.regions == [0, 1, 2] and plan.start_rule == "contains" and plan.target_rule == "contains"


def test_waypoints_interleave_centres_endpoints_and_midpoints():
    plan = planner(chain()).plan((1.5, 1.5), (7.5, 1.5))
    assert plan.waypoints == [(1.5, 1.5), (2.5, 1.5), (3.0, 1.5), (3.5, 1.5), (4.5, 1.5),
                              (5.5, 1.5), (6.0, 1.5), (6.5, 1.5), (7.5, 1.5)]
    assert math.isclose(plan.cost_m, 6.0)


def test_the_midpoint_of_a_transition_round_a_corner_is_on_the_robots_path_not_in_the_corner():
    """Two rooms joined through an L of hallway: the robot left region 0 heading east, turned
    the corner at (6, 1) and entered region 1 from below. The straight midpoint between the two
    endpoints lies in the wall block the corner goes round; IV's "midpoint on the path" does not."""
    from dataclasses import replace

    from services.explorer.skeleton import Region, build_skeleton, to_message

    regions = [Region(1.0, 1.0, 1.0, 1), Region(6.0, 6.0, 1.0, 1)]
    path = np.array([[1.0, 1.0], [3.0, 1.0], [6.0, 1.0], [6.0, 4.0], [6.0, 6.0]])
    sk = build_skeleton(None, regions, path)
    edge = sk.edges[(0, 1)]
    assert edge.endpoint_a == (2.0, 1.0) and edge.endpoint_b == (6.0, 5.0)
    assert edge.midpoint == pytest.approx((6.0, 1.0))  # 4 m along the 8 m transition: the corner the robot turned
    msg = to_message(sk, "t")
    cfg = Config().planner
    straight = SkeletonPlanner(cfg)
    straight.update(msg)
    assert straight.plan((1.0, 1.0), (6.0, 6.0)).waypoints[2] == (4.0, 3.0)  # ours: inside the block at the corner
    on_path = SkeletonPlanner(replace(cfg, edge_midpoint="path"))
    on_path.update(msg)
    assert on_path.plan((1.0, 1.0), (6.0, 6.0)).waypoints == [(1.0, 1.0), (2.0, 1.0), (6.0, 1.0), (6.0, 5.0), (6.0, 6.0)]


def test_a_target_seen_from_a_region_picks_that_region():
    # a 30 m hallway: the view recorded at region 3 (x = 10.5) looks down it toward +x
    cfg = Config()
    sim = Simulator(box_world(30.0, 3.0), cfg)
    views = []
    for k in range(4):
        v = sim.reset("t", Pose(1.5 + 3.0 * k, 1.5, 0.0))
        views.append((0.0, v.ranges))
    angle = (cfg.laser.angle_min_rad, cfg.laser.angle_increment_rad)
    p = planner(chain(views=views, angle=angle))
    k, rule = p.endpoint((20.0, 1.5))
    assert rule == "visible" and k == 3  # the nearest of the regions that see it
    # with a cap (the authors' code: 20 m), a region farther away than it (x = 1.5: 18.5 m) no longer sees it
    assert 0 in p.model.seeing((20.0, 1.5)) and 0 not in p.model.seeing((20.0, 1.5), within_m=9.0)


def test_a_target_behind_a_wall_is_not_visible():
    # the same hallway with a wall across it at x = 15: views stop there
    cfg = Config()
    world = box_world(30.0, 3.0, extra=[[15.0, 0.0, 15.0, 3.0]])
    sim = Simulator(world, cfg)
    views = [(0.0, sim.reset("t", Pose(1.5 + 3.0 * k, 1.5, 0.0)).ranges) for k in range(4)]
    p = planner(chain(views=views, angle=(cfg.laser.angle_min_rad, cfg.laser.angle_increment_rad)))
    assert p.model.seeing((20.0, 1.5)) == []
    k, rule = p.endpoint((20.0, 1.5))
    assert rule == "score"


def test_without_containment_or_visibility_the_best_score_wins():
    # region 1 has degree 3 (an extra spur); a point equally near regions 0 and 1 goes to 1
    spur = RegionMsg(4.5, 4.5, 1.0, 2)
    msg = chain()
    msg = SkeletonUpdate("t", 1, 0, 0.0, [*msg.regions, spur],
                         [*msg.edges, EdgeMsg(1, 4, 1.0, 4.5, 2.5, 4.5, 3.5)], True)
    p = planner(msg)
    k, rule = p.endpoint((3.0, -3.0))
    assert rule == "score" and k == 1
    # s = -5 x distance + degree: a far, well-connected region loses to a near one
    k, _ = p.endpoint((1.0, -1.0))
    assert k == 0


def test_a_target_beyond_a_big_regions_edge_goes_to_it_when_the_score_measures_from_the_edge():
    """The authors' code scores -3 x (distance - radius) + degree: a big region whose edge is
    nearer the target than a small region's centre wins, where the paper's -5 x distance from
    the centre takes the small one."""
    from dataclasses import replace

    regions = [RegionMsg(0.0, 0.0, 0.5, 1), RegionMsg(8.0, 0.0, 5.0, 1)]
    msg = SkeletonUpdate("t", 1, 0, 0.0, regions, [EdgeMsg(0, 1, 2.5, 0.5, 0.0, 3.0, 0.0)], True)
    target = (3.5, 3.8)  # 5.2 m from region 0's centre, 5.9 m from region 1's (0.9 m from its edge)
    assert planner(msg).endpoint(target) == (0, "score")
    authors = SkeletonPlanner(replace(Config().planner, score_distance_weight=3.0, score_from_edge=True))
    authors.update(msg)
    assert authors.endpoint(target) == (1, "score")


def test_the_planner_keeps_the_newest_skeleton_version():
    p = SkeletonPlanner(Config().planner)
    assert p.update(chain(n=3, version=2))
    assert not p.update(chain(n=5, version=1))  # an older version arriving late is ignored
    assert len(p.model.centres) == 3
    assert p.update(chain(n=5, version=3)) and len(p.model.centres) == 5


def test_a_star_finds_the_cheapest_route_through_a_loop():
    # a square loop 0-1-2-3 plus a long way round; A* agrees with Dijkstra on every pair
    regions = [RegionMsg(x, y, 0.5) for x, y in [(0, 0), (4, 0), (4, 4), (0, 4), (8, 2)]]
    edges = [EdgeMsg(0, 1, 3.0, 0.5, 0, 3.5, 0), EdgeMsg(1, 2, 3.0, 4, 0.5, 4, 3.5),
             EdgeMsg(2, 3, 3.0, 3.5, 4, 0.5, 4), EdgeMsg(3, 0, 3.0, 0, 3.5, 0, 0.5),
             EdgeMsg(1, 4, 9.0, 4.5, 0, 7.5, 2), EdgeMsg(4, 2, 9.0, 7.5, 2, 4.5, 4)]
    p = planner(SkeletonUpdate("t", 1, 0, 0.0, regions, edges, True))
    g = p.model.graph
    for a in range(5):
        for b in range(5):
            plan = p.plan((regions[a].x, regions[a].y), (regions[b].x, regions[b].y))
            expected = nx.dijkstra_path_length(g, a, b, weight="cost")
            got = sum(g[u][v]["cost"] for u, v in zip(plan.regions[:-1], plan.regions[1:]))
            assert math.isclose(got, expected)


def test_an_empty_or_disconnected_skeleton_gives_no_plan():
    assert SkeletonPlanner(Config().planner).plan((0, 0), (1, 1)) is None
    two = SkeletonUpdate("t", 1, 0, 0.0, [RegionMsg(0, 0, 1.0), RegionMsg(10, 0, 1.0)], [], True)
    assert planner(two).plan((0, 0), (10, 0)) is None


def test_grid_baseline_goes_round_a_wall_and_counts_its_graph():
    # a 20 x 10 m room split by a wall with a 2 m gap at the top
    segs = [[0, 0, 20, 0], [20, 0, 20, 10], [20, 10, 0, 10], [0, 10, 0, 0], [10, 0, 10, 8]]
    world = World("split", np.array(segs, float), StartPose(2, 2, 0), (0, 0, 20, 10))
    grid = GridPlanner(world, 0.4, 0.2)
    path = grid.plan((2.0, 2.0), (18.0, 2.0))
    assert path is not None and max(y for _, y in path) > 8.0  # through the gap
    length = sum(math.dist(p, q) for p, q in zip(path[:-1], path[1:]))
    assert length > 2 * math.hypot(8.0, 7.0) - 1.0
    assert grid.vertices > 3000 and grid.edges > 3 * grid.vertices


def test_a_target_whose_door_opens_on_a_far_corridor_is_planned_to_the_region_its_way_leads_from():
    """A loop of four regions; the target sits nearest region 3 as the crow flies (the paper's
    score picks it), but its office's door opens beside region 1, and the sensed map's way from
    region 3 runs the long way round (14 m) while from region 1 it is 2 m. With the legs, the plan
    ends at region 1, the cheaper whole way, and it starts where the start's leg is cheapest."""
    regions = [RegionMsg(x, y, 0.5) for x, y in [(0, 0), (8, 0), (8, 8), (0, 8)]]
    edges = [EdgeMsg(0, 1, 7.0, 0.5, 0, 7.5, 0), EdgeMsg(1, 2, 7.0, 8, 0.5, 8, 7.5),
             EdgeMsg(2, 3, 7.0, 7.5, 8, 0.5, 8), EdgeMsg(3, 0, 7.0, 0, 7.5, 0, 0.5)]
    p = planner(SkeletonUpdate("t", 1, 0, 0.0, regions, edges, True))
    start, target = (0.2, 0.1), (3.0, 5.0)
    assert p.endpoint(target) == (3, "score")
    by_rules = p.plan(start, target)
    assert by_rules.regions == [0, 3] and by_rules.target_rule == "score"
    plan = p.plan(start, target, {0: 0.2}, {3: 14.0, 1: 2.0})
    assert plan.regions == [0, 1] and (plan.start_rule, plan.target_rule) == ("sensed", "sensed")
    # a start leg that makes region 3 cheaper to begin from moves the start there instead
    assert p.plan(start, target, {0: 30.0, 3: 1.0}, {3: 14.0, 1: 2.0}).regions == [3]
    # legs only at one end: the other keeps its rule
    assert p.plan(start, target, None, {1: 2.0}).start_rule == "contains"
    # legs to no region of the skeleton (or unreachable): no plan by legs, as with no way on the skeleton
    two = SkeletonUpdate("t", 1, 0, 0.0, [RegionMsg(0, 0, 1.0), RegionMsg(10, 0, 1.0)], [], True)
    assert planner(two).plan((0, 0), (10, 0), {0: 0.0}, {1: 1.0}) is None
