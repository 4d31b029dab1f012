"""A stalled robot retraces its own trail (services/arbiter/stall.py): the detector, the way back,
and the navigator's change of plan, replayed the same by a restarted arbiter."""

import math

import numpy as np

from services.advisors.base import Rule, Ruling
from services.advisors.panel import Panel
from services.arbiter.stall import ProgressWatch, SpinWatch, retrace_waypoints, retrace_waypoints_reference
from services.arbiter.tasks import Navigator
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import Action, Pose
from tests.helpers.simulation import box_world


def test_a_robot_looping_between_two_poses_is_stalled_once_the_decisions_run_out():
    watch = ProgressWatch(stall_decisions=40)
    loop = [(10.3, 25.7), (9.2, 24.5)] * 40  # the stranded GCWorld run: two poses, forever
    stalled = [watch.observe(x, y, k, 0) for k, (x, y) in enumerate(loop)]
    assert stalled.index(True) == 40 + 1  # the second cell was new at decision 1
    assert all(stalled[41:])


def test_a_robot_entering_new_cells_or_passing_waypoints_is_never_stalled():
    along = ProgressWatch(stall_decisions=10)
    assert not any(along.observe(0.5 * k, 0.0, k, 0) for k in range(200))  # a new metre every two moves
    spinning_past_waypoints = ProgressWatch(stall_decisions=10)
    # standing in one cell, but the plan's waypoints keep being passed (a plan over known ground)
    assert not any(spinning_past_waypoints.observe(0.2, 0.2, k, k // 5) for k in range(200))
    off = ProgressWatch(stall_decisions=0)
    assert not any(off.observe(0.2, 0.2, k, 0) for k in range(200))


def test_the_way_out_of_a_stall_starts_where_the_robot_came_in_and_walks_back_its_trail():
    trail = [(float(x), 0.0) for x in np.arange(0.0, 10.01, 0.5)]  # down a corridor to x = 10
    loop = [(10.3, 0.4), (10.8, 0.0)] * 20  # then stuck at its end
    way = retrace_waypoints(np.array(trail + loop), recent=40, back_m=3.0)
    assert way[:2] == [(10.3, 0.4), (10.0, 0.0)]  # where it came into the stalled area, and from where
    centre = np.mean(loop, axis=0)
    radius = max(math.dist(p, centre) for p in loop)
    assert math.dist(way[-1], centre) >= radius + 3.0  # far enough back
    assert all(b[0] < a[0] for a, b in zip(way, way[1:]))  # back along the corridor, in order
    assert all(math.dist(a, b) >= 0.4 - 1e-9 for a, b in zip(way, way[1:]))
    # a path that never left the stalled area has nothing to retrace
    assert retrace_waypoints(np.array(loop), recent=40, back_m=3.0) == []


def test_the_way_back_equals_its_slow_definition_on_random_trails():
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = int(rng.integers(2, 120))
        path = np.cumsum(rng.normal(0.0, 0.6, size=(n, 2)), axis=0)
        recent, back = int(rng.integers(1, n + 2)), float(rng.uniform(0.5, 8.0))
        assert retrace_waypoints(path, recent, back) == retrace_waypoints_reference(path, recent, back)


class Spin(Rule):
    """A stand-in that keeps the robot turning on the spot (a rescue loop that goes nowhere)."""

    name = "spin"

    def rule(self, s):
        return Ruling(mandate=Action("left", 3), reason="spin")


def spinning_navigator(cfg: Config):
    world = box_world()
    panel = Panel(cfg, world.bounds)
    panel.tier1, panel.tier3 = [Spin()], []
    trail = [(float(x), 1.5) for x in np.arange(1.0, 10.0, 0.5)]  # how the robot came to (10, 1.5)
    nav = Navigator(cfg, panel.advise, path=trail)
    sim = Simulator(world, cfg)
    view = sim.reset("t", Pose(10.0, 1.5, 0.0))
    return nav, sim, view


def test_a_navigator_whose_rules_spin_it_in_place_retraces_its_trail_and_keeps_the_plan_after_it():
    cfg = Config()
    cfg.navigation.stall_decisions = 20
    nav, sim, view = spinning_navigator(cfg)
    nav.begin((20.0, 1.5), view)
    views = [view]
    for _ in range(21):
        views.append(sim.act(views[-1].step, nav.decide(views[-1])))
    assert nav.plan is not None and nav._record.retraces == 1
    way = nav.plan.waypoints
    assert way[0] == (10.0, 1.5) and way[1] == (9.5, 1.5)  # where it came in, then back along the trail it came by
    assert way[-1][0] <= 10.0 - cfg.navigation.retrace_m
    assert nav.plan.start_rule == "retrace" and nav.next_waypoint == 0

    # a restarted arbiter replaying the same views makes the same change of plan at the same step
    again = Navigator(cfg, lambda req, v: None, path=nav.path[:len(nav.path)])
    again.resume((20.0, 1.5), views[0], views[1:])
    assert again.plan.waypoints == nav.plan.waypoints and again._record.retraces == 1


def test_a_robot_turning_where_it_stands_has_spun_once_its_turns_add_up_to_a_full_circle():
    watch = SpinWatch(full_rad=2.0 * math.pi)
    assert not watch.observe(10.0, 1.5, 0.0)
    headings = [math.pi / 2, math.pi, -math.pi / 2]  # three quarter turns left (through the wrap at pi)
    assert not any(watch.observe(10.0, 1.5, th) for th in headings)
    assert watch.observe(10.01, 1.5, 0.0)  # the fourth, with a centimetre of drift: a full circle in place
    watch.retraced()
    assert not watch.observe(10.0, 1.5, math.pi / 2)
    # swinging back and forth adds up too; a move of more than 5 cm starts afresh
    assert not watch.observe(10.2, 1.5, math.pi / 2)
    assert not any(watch.observe(10.2, 1.5, th) for th in [0.0, math.pi / 2, 0.0])
    assert watch.observe(10.2, 1.5, math.pi / 2)
    assert not SpinWatch(full_rad=0.0).observe(10.0, 1.5, 0.0)  # off


def test_a_navigator_that_spins_a_full_circle_in_place_retraces_its_trail_at_once():
    cfg = Config()
    cfg.navigation.stall_decisions = 0
    cfg.navigation.spin_retrace_rad = 2.0 * math.pi
    nav, sim, view = spinning_navigator(cfg)  # turns of 90 degrees left, for ever
    nav.begin((20.0, 1.5), view)
    views = [view]
    for _ in range(4):
        views.append(sim.act(views[-1].step, nav.decide(views[-1])))
    assert nav._record.retraces == 0
    views.append(sim.act(views[-1].step, nav.decide(views[-1])))  # the fifth decision sees four quarter turns
    assert nav._record.retraces == 1 and nav.plan.start_rule == "retrace"
    # out of the area of its last 10 positions (GetOut's confinement): five spun at (10, 1.5), five of the trail
    way = nav.plan.waypoints
    assert way[0] == (7.5, 1.5) and way[1] == (7.0, 1.5) and way[-1][0] <= 7.5 - cfg.navigation.retrace_m

    # a restarted arbiter's path holds every view up to the current one (the last, not yet decided on)
    again = Navigator(cfg, lambda req, v: None, path=nav.path + [(views[-1].pose.x, views[-1].pose.y)])
    again.resume((20.0, 1.5), views[0], views[1:])
    assert again.plan.waypoints == nav.plan.waypoints and again._record.retraces == 1
