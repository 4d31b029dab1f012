"""Each advisor in a situation it was made for, with real views from the simulator."""

import dataclasses
import math

import numpy as np
import pytest

from services.advisors.base import Ruling, Situation
from services.advisors.panel import Panel, load_advisors, situation as situation_of
from services.advisors.registry import advisor_class
from services.simulator.core import Simulator
from shared.config import Config, ConfigError, apply_overrides
from shared.messages import Action, AdviseRequest, Point, Pose
from tests.helpers.simulation import box_world

CFG = Config()
HALLWAY = box_world(30.0, 3.0)  # 30 m long, 3 m wide, walls all round
ROOM = box_world(20.0, 20.0)
BLOCKED_HALLWAY = box_world(30.0, 3.0, extra=[[5.0, 0.0, 5.0, 3.0]])  # a wall across at x = 5
_SIMS: dict[int, Simulator] = {}


def situation(world, x, y, theta, target=(25.0, 1.5), **kw) -> Situation:
    sim = _SIMS.setdefault(id(world), Simulator(world, CFG))
    view = sim.reset("t", Pose(x, y, theta))
    return situation_of(view, target, CFG, **kw)


def advisor(name):
    return advisor_class(name)()


def comments(name, s):
    return dict(zip(s.actions, advisor(name).comment(s, s.actions)))


F = [Action("forward", k) for k in range(6)]  # 0.1, 0.2, 0.4, 0.8, 1.6, 3.2 m
L = [Action("left", k) for k in range(4)]  # 5, 15, 45, 90 degrees
R = [Action("right", k) for k in range(4)]
PAUSE = Action("pause", 0)


# -- tier 1 -----------------------------------------------------------------------------------

def test_victory_takes_a_visible_target():
    s = situation(HALLWAY, 2.0, 1.5, 0.0, target=(7.0, 1.5))
    assert advisor("Victory").rule(s).mandate == F[5]  # 3.2 m, the longest that does not overshoot 5 m
    near = situation(HALLWAY, 2.0, 1.5, 0.0, target=(2.5, 1.5))
    assert advisor("Victory").rule(near).mandate == F[2]  # 0.4 m of 0.5 m


def test_victory_first_turns_to_face_a_visible_target_off_its_heading():
    s = situation(ROOM, 5.0, 5.0, 0.0, target=(10.0, 10.0))
    assert advisor("Victory").rule(s).mandate == L[2]  # 45 degrees to the left


def test_a_target_behind_a_wall_is_not_visible():
    s = situation(BLOCKED_HALLWAY, 2.0, 1.5, 0.0, target=(22.0, 1.5))
    assert advisor("Victory").rule(s).mandate is None


def test_a_target_behind_the_robot_is_not_in_sight():
    s = situation(HALLWAY, 10.0, 1.5, 0.0, target=(4.0, 1.5))
    assert advisor("Victory").rule(s).mandate is None


def test_avoid_obstacles_vetoes_a_forward_move_into_a_wall_half_a_metre_ahead():
    s = situation(HALLWAY, 29.1, 1.5, 0.0)  # centre 0.9 m from the end wall: 0.5 m between body and wall
    vetoes = advisor("AvoidObstacles").rule(s).vetoes
    assert {F[3], F[4], F[5]} <= vetoes
    assert not vetoes & {F[0], F[1], F[2], PAUSE, L[3], R[3]}


def test_avoid_obstacles_vetoes_a_turn_that_faces_a_wall_at_its_elbow():
    s = situation(HALLWAY, 10.0, 0.45, 0.0)  # 5 cm between the body and the right-hand wall
    vetoes = advisor("AvoidObstacles").rule(s).vetoes
    assert R[3] in vetoes and L[3] not in vetoes and F[5] not in vetoes


def test_avoid_obstacles_by_the_laser_rule_keeps_a_robot_beside_a_wall_to_short_steps():
    from dataclasses import replace

    s = situation(HALLWAY, 10.0, 0.8, 0.0)  # 0.8 m from the right-hand wall, the hallway open ahead
    body = advisor("AvoidObstacles")
    assert not body.rule(s).vetoes & set(F)  # the body's run ahead is clear: even 3.2 m
    laser = advisor("AvoidObstacles")
    laser.params = replace(laser.params, rule="laser")
    vetoes = laser.rule(s).vetoes  # the 30-degree cone meets the wall 1.6 m off: 1.5 m clear
    assert {F[4], F[5]} <= vetoes and not vetoes & {F[0], F[1], F[2], F[3]}


def test_avoid_obstacles_by_the_laser_rule_lets_a_robot_in_a_slit_turn_round():
    from dataclasses import replace

    cfg = apply_overrides(Config(), ["robot.body_width_m=0.2"])
    view = Simulator(NOTCH, cfg).reset("t", Pose(1.838, 0.692, 0.079))
    s = situation_of(view, (3.5, 2.5), cfg, previous=F[2], recent=[(1.438, 0.696), (1.838, 0.692)])
    rule = advisor("AvoidObstacles")
    assert {L[3], R[3]} <= rule.rule(s).vetoes  # the body would have under 0.1 m ahead after a quarter turn
    rule.params = replace(rule.params, rule="laser")
    vetoes = rule.rule(s).vetoes
    assert not vetoes & {L[3], R[3]}  # but the laser reaches 0.11-0.16 m there: the turn is allowed
    assert set(F) <= vetoes  # and no step east, deeper into the slit


def test_avoid_obstacles_vetoes_repeating_a_forward_move_that_just_collided_in_place():
    s = situation(HALLWAY, 10.0, 1.5, 0.0, previous=F[4], recent=[(10.0, 1.5), (10.0, 1.5)])
    assert F[4] not in advisor("AvoidObstacles").rule(s).vetoes  # no collision: the hallway is open
    s.view = dataclasses.replace(s.view, collided=True)
    vetoes = advisor("AvoidObstacles").rule(s).vetoes
    assert {F[4], F[5]} <= vetoes and not vetoes & {F[0], F[1], F[2], F[3]}
    s.recent = [(9.0, 1.5), (10.0, 1.5)]  # it collided after a metre of progress: nothing to learn
    assert F[4] not in advisor("AvoidObstacles").rule(s).vetoes


def test_not_opposite_vetoes_undoing_the_last_turn():
    s = situation(HALLWAY, 10.0, 1.5, 0.0, previous=L[1])
    assert advisor("NotOpposite").rule(s).vetoes == frozenset(R)
    s = situation(HALLWAY, 10.0, 1.5, 0.0, previous=R[3])
    assert advisor("NotOpposite").rule(s).vetoes == frozenset(L)
    s = situation(HALLWAY, 10.0, 1.5, 0.0, previous=F[2])
    assert advisor("NotOpposite").rule(s).vetoes == frozenset()


def test_enforcer_heads_for_the_next_waypoint():
    plan = dict(waypoints=[(5.2, 5.0), (10.0, 10.0)], next_waypoint=0)
    s = situation(ROOM, 5.0, 5.0, 0.0, **plan)  # the first waypoint is underfoot (visited)
    assert advisor("Enforcer").rule(s).mandate == L[2]
    s = situation(ROOM, 5.0, 5.0, math.pi / 4, **plan)
    assert advisor("Enforcer").rule(s).mandate == F[5]


def test_enforcer_skips_to_the_farthest_of_the_next_waypoints_in_sight():
    plan = dict(waypoints=[(5.2, 5.0), (6.0, 6.0), (10.0, 5.0)], next_waypoint=0)
    s = situation(ROOM, 5.0, 5.0, 0.0, **plan)
    ruling = advisor("Enforcer").rule(s)
    assert ruling.mandate == F[5] and "waypoint 2" in ruling.reason
    behind_wall = dict(waypoints=[(4.0, 1.5), (7.0, 1.5)], next_waypoint=0)
    s = situation(BLOCKED_HALLWAY, 3.0, 1.5, 0.0, **behind_wall)  # the second lies beyond the wall at x = 5
    ruling = advisor("Enforcer").rule(s)
    assert "waypoint 0" in ruling.reason
    s = situation(ROOM, 5.0, 5.0, math.pi / 4, waypoints=plan["waypoints"], next_waypoint=3)
    assert advisor("Enforcer").rule(s).mandate is None  # the plan is done


def test_enforcer_steering_as_the_authors_never_turns_past_a_waypoint_70_degrees_to_the_left():
    # a waypoint 70 degrees left: ours takes the nearest rotation (90, 20 past it, and NotOpposite then
    # forbids the turn back), the authors' moveTowards the largest one short of it (45)
    at = (5.0 + 4.0 * math.cos(math.radians(70)), 5.0 + 4.0 * math.sin(math.radians(70)))
    assert advisor("Enforcer").rule(situation(ROOM, 5.0, 5.0, 0.0, waypoints=[at])).mandate == L[3]
    s = situation(ROOM, 5.0, 5.0, 0.0, waypoints=[at], steer="authors")
    assert advisor("Enforcer").rule(s).mandate == L[2]
    # within the smallest rotation (5 degrees) of the bearing it goes straight on (ours turns 5 degrees)
    near = (5.0 + 4.0 * math.cos(math.radians(4)), 5.0 + 4.0 * math.sin(math.radians(4)))
    assert advisor("Enforcer").rule(situation(ROOM, 5.0, 5.0, 0.0, waypoints=[near])).mandate == L[0]
    assert advisor("Enforcer").rule(situation(ROOM, 5.0, 5.0, 0.0, waypoints=[near], steer="authors")).mandate \
        == F[5]


def test_enforcer_steering_as_the_authors_takes_the_longest_move_an_earlier_veto_leaves_standing():
    plan = dict(waypoints=[(12.0, 5.0)], steer="authors")
    s = situation(ROOM, 5.0, 5.0, 0.0, **plan)
    assert advisor("Enforcer").rule(s).mandate == F[5]
    s = situation(ROOM, 5.0, 5.0, 0.0, vetoed=frozenset(F[3:]), **plan)  # AvoidObstacles' cone said 0.4 m at most
    assert advisor("Enforcer").rule(s).mandate == F[2]
    # every turn short of the bearing vetoed: no mandate (the authors' Enforcer makes no decision then)
    s = situation(ROOM, 5.0, 5.0, -math.pi / 2, vetoed=frozenset(L), **plan)
    ruling = advisor("Enforcer").rule(s)
    assert ruling.mandate is None


def test_a_robot_turning_toward_a_waypoint_keeps_it_when_the_turn_brings_a_later_one_into_sight():
    # a plan that bends round the robot: the next waypoint 60 degrees right, the one after it 140
    # degrees right (beyond the laser's 110); turning toward the first brings the second into sight
    def around(deg):
        return (10.0 + 3.0 * math.cos(math.radians(deg)), 10.0 + 3.0 * math.sin(math.radians(deg)))
    plan = dict(waypoints=[around(-60), around(-140)], steer="authors")
    held = advisor_class("Enforcer")(advisor_class("Enforcer").Params(hold_while_turning=True))
    first = held.rule(situation(ROOM, 10.0, 10.0, 0.0, **plan))
    assert first.mandate == R[2] and "waypoint 0" in first.reason  # 45 degrees, short of 60
    turned = situation(ROOM, 10.0, 10.0, -math.pi / 4, previous=R[2], **plan)
    # without the hold, the farthest in sight is now the second, 95 degrees off: round it goes
    assert "waypoint 1" in advisor("Enforcer").rule(turned).reason
    ruling = held.rule(turned)
    assert ruling.mandate == R[1] and "waypoint 0" in ruling.reason and "held" in ruling.reason
    # once the robot has moved, the farthest waypoint in sight is its aim again
    moved = situation(ROOM, 9.6, 9.6, -math.pi / 4, previous=F[3], **plan)
    assert "waypoint 1" in held.rule(moved).reason


def test_the_panel_shows_each_rule_the_vetoes_of_the_rules_before_it():
    seen = []

    class Spy:
        name = "Spy"

        def rule(self, s):
            seen.append(s.vetoed)
            return Ruling()

    panel = Panel(CFG, HALLWAY.bounds)
    panel.tier1 = [advisor_class("NotOpposite")(), Spy()]
    panel.tier1[0].name = "NotOpposite"
    sim = Simulator(HALLWAY, CFG)
    sim.reset("t", Pose(10.0, 1.5, 0.0))
    view = sim.act(0, L[1])
    panel.advise(AdviseRequest("t", view.step, Point(25.0, 1.5), b"", 0, 1, b"", b""), view)
    assert seen == [frozenset(R)]


def test_enforcer_ignores_a_waypoint_behind_a_wall():
    s = situation(BLOCKED_HALLWAY, 2.0, 1.5, 0.0, waypoints=[(9.0, 1.5)])
    assert advisor("Enforcer").rule(s).mandate is None


def test_get_out_frees_a_confined_robot():
    jitter = [(29.0 + 0.2 * math.cos(k), 1.5 + 0.2 * math.sin(k)) for k in range(12)]
    facing_the_end = situation(HALLWAY, 29.1, 1.5, 0.0, recent=jitter)
    mandate = advisor("GetOut").rule(facing_the_end).mandate
    assert mandate in (L[3], R[3])  # nothing open ahead: turn 90 degrees toward the side walls' room
    facing_down = situation(HALLWAY, 29.1, 1.5, math.pi, recent=jitter)
    assert advisor("GetOut").rule(facing_down).mandate == F[5]  # the hallway is open ahead: leave
    wandering = [(29.0 - 2.0 * k, 1.5) for k in range(12)]
    assert advisor("GetOut").rule(situation(HALLWAY, 29.1, 1.5, 0.0, recent=wandering)).mandate is None
    assert advisor("GetOut").rule(situation(HALLWAY, 29.1, 1.5, 0.0, recent=jitter[:5])).mandate is None



# A notch in GCWorld's walls (gradcenter-5S.xml near (21.8, 26.7), shifted by (-20, -26)): a slit
# 0.27 m high and 0.5 m deep between a wall and a door frame, that a 0.2 m body can drive into.
NOTCH = box_world(4.0, 3.0, extra=[
    [-0.075, 0.528, 1.934, 0.528], [1.934, 0.528, 2.017, 0.619], [2.017, 0.619, 2.101, 0.62],
    [2.101, 0.62, 2.184, 0.711], [2.184, 0.711, 2.101, 0.802], [2.101, 0.802, 1.683, 0.802],
    [1.683, 0.802, 1.682, 1.263], [1.682, 1.263, 2.101, 1.264], [2.101, 1.264, 2.184, 1.356],
    [2.184, 1.356, 2.184, 1.448], [2.184, 1.448, 2.101, 1.539], [2.101, 1.539, 1.933, 1.632],
    [1.933, 1.632, 1.933, 3.0]])


@pytest.mark.parametrize("binding", [False, True])
def test_get_out_turns_a_robot_wedged_in_a_slit_round_only_when_its_turn_overrides_the_vetoes(binding):
    """SemaFORR-A's strand on GCWorld (list 2, seed 4, 0.2 m body): wedged in the notch, every
    turn but 5 degrees leaves the body under 0.1 m ahead (AvoidObstacles by the body rule) and
    the 5-degree one back is NotOpposite's; the authors' controller takes GetOut's turn unchecked."""
    from services.arbiter.core import Arbiter
    from shared.config import load_config

    cfg = load_config(None, ["robot.body_width_m=0.2", "advisors.tier1.AvoidObstacles.params.rule=body",
                             f"advisors.tier1.GetOut.params.turns_override_vetoes={str(binding).lower()}",
                             "advisors.tier1.GetOut.params.retrace=false"], "paper")  # ours, not the authors' (below)
    view = Simulator(NOTCH, cfg).reset("t", Pose(1.838, 0.692, 0.079))
    s = situation_of(view, (3.5, 2.5), cfg, previous=L[0], recent=[(1.838, 0.692)] * 12)
    tier1, _ = load_advisors(cfg)
    rulings = [(a.name, a.rule(s)) for a in tier1]
    vetoed = set().union(*(r.vetoes for _, r in rulings))
    assert all(a in vetoed for a in s.actions if a.kind != "pause" and a != L[0])  # wedged: hardly a move left
    d = Arbiter(0).resolve(s.actions, rulings, [], len(cfg.actions.rotate_rad) - 1)
    get_out = dict(rulings)["GetOut"]
    assert get_out.mandate is not None and get_out.mandate.kind in ("left", "right") and get_out.binding == binding
    if binding:
        assert d.tier == 1 and d.advisor == "GetOut" and d.action == get_out.mandate
    else:
        assert d.advisor != "GetOut"  # its turn was vetoed: the robot stays wedged


def test_get_out_whose_turns_override_the_vetoes_keeps_turning_one_way_in_open_space():
    """Confined in the middle of a room, with more room a quarter turn either way than ahead: a
    turn that NotOpposite cannot stop must not undo the last one, or it swings back and forth."""
    from dataclasses import replace

    rule = advisor("GetOut")
    rule.params = replace(rule.params, turns_override_vetoes=True)
    jitter = [(10.0 + 0.2 * math.cos(k), 5.0 + 0.2 * math.sin(k)) for k in range(12)]
    wide = box_world(20.0, 10.0)  # 5 m ahead (facing +y) and 10 m to either side
    first = rule.rule(situation(wide, 10.0, 5.0, math.pi / 2, recent=jitter, previous=L[3]))
    assert first.binding and first.mandate.kind == "left"  # right has as much room, but that would undo the turn
    assert rule.rule(situation(wide, 10.0, 5.0, math.pi / 2, recent=jitter, previous=R[3])).mandate.kind == "right"


POCKET = box_world(30.0, 3.0, extra=[[20.0, 1.075, 30.0, 1.075], [20.0, 1.925, 30.0, 1.925]])  # 0.85 m wide


def test_unwedge_backs_a_robot_out_of_a_pocket_the_way_it_came():
    came_from = [(28.0, 1.5)] + [(29.55, 1.5)] * 10  # drove in, then stood still for ten decisions
    facing_the_end = situation(POCKET, 29.55, 1.5, 0.0, recent=came_from, step_in_task=20)
    assert set(F) <= advisor("AvoidObstacles").rule(facing_the_end).vetoes  # no forward move left
    assert advisor("Unwedge").rule(facing_the_end).mandate in (L[3], R[3])  # turn toward where it was
    facing_out = situation(POCKET, 29.55, 1.5, math.pi, recent=came_from, step_in_task=20)
    assert advisor("Unwedge").rule(facing_out).mandate == F[3]  # 0.8 m: the longest not past 1.55 m



def test_unwedge_marks_the_pocket_as_a_tight_spot_once_the_robot_is_out():
    from services.advisors.sensed import SensedMap

    sensed = SensedMap(POCKET.bounds)
    unwedge = advisor("Unwedge")
    came_from = [(28.0, 1.5)] + [(29.55, 1.5)] * 10
    unwedge.rule(situation(POCKET, 29.55, 1.5, math.pi, recent=came_from, step_in_task=20, sensed=sensed))
    assert sensed.blocks == 0  # not while the robot is still in there: no way would leave it
    out = came_from + [(28.75, 1.5)]
    unwedge.rule(situation(POCKET, 28.75, 1.5, math.pi, recent=out, step_in_task=21, sensed=sensed))
    row, col = sensed.cell_of(29.55, 1.5)
    assert sensed.blocks == 1 and sensed.blocked[row, col]  # FindAWay's ways now keep out of the pocket

def test_unwedge_with_no_room_anywhere_turns_to_new_headings_after_each_full_circle():
    """Willow at `329a8cc`, SemaFORR-A: in a notch the one heading with room was barred (a move
    along it had collided), and quarter turns cycled through the same four headings for 26
    targets. After a full circle of quarter turns at one spot Unwedge turns by 45 degrees once,
    after the next by 15, so every circle faces headings the last one did not."""
    box = box_world(0.9, 0.9)  # the 0.8 m body fits, and turns, but cannot move
    unwedge, theta, turned = advisor("Unwedge"), 0.0, []
    still = [(0.45, 0.45)] * 11
    for k in range(12):
        s = situation(box, 0.45, 0.45, theta, recent=still, step_in_task=20 + k)
        r = unwedge.rule(s)
        assert r.mandate is not None and r.mandate.kind == "left" and "look elsewhere" in r.reason
        turned.append(r.mandate)
        theta += CFG.actions.rotate_rad[r.mandate.size]
    assert turned == [L[3]] * 4 + [L[2]] + [L[3]] * 4 + [L[1]] + [L[3]] * 2
    faced = [round(math.degrees(sum(CFG.actions.rotate_rad[a.size] for a in turned[:n]))) % 360 for n in range(12)]
    assert faced[:5] == [0, 90, 180, 270, 0] and faced[5:10] == [45, 135, 225, 315, 45] and faced[10:] == [60, 150]


def test_unwedge_remembers_each_heading_whose_own_view_showed_no_room_until_the_robot_moves():
    """Willow, list 5, seed 1, two failures kept: wedged at (21.75, 30.45), the view facing
    -0.10 rad showed no room for a move, while the view facing 1.47 showed 3 m there (the laser's
    field leaves out what stands beside the body's path); Unwedge turned between the two for 22
    targets. Each heading whose own view showed no room is kept while the robot stands there, and
    no turn toward room goes back to one (the box below: every heading is one, so only the turns
    to look elsewhere are left); once the robot stands elsewhere they are forgotten."""
    box = box_world(0.9, 0.9)
    unwedge, still = advisor("Unwedge"), [(0.45, 0.45)] * 11
    for k, theta in enumerate((0.0, math.pi / 2)):
        unwedge.rule(situation(box, 0.45, 0.45, theta, recent=still, step_in_task=20 + k))
    assert unwedge.unroomy_at == (0.45, 0.45) and unwedge.unroomy == [0.0, math.pi / 2]
    unwedge.rule(situation(box, 0.45, 0.5, 0.0, recent=[(0.45, 0.5)] * 11, step_in_task=30))
    assert unwedge.unroomy_at == (0.45, 0.5) and unwedge.unroomy == [0.0]  # a new spot: from nothing


def test_unwedge_leaves_a_moving_robot_alone():
    driving = [(20.0 + 0.8 * k, 1.5) for k in range(11)]
    assert advisor("Unwedge").rule(situation(POCKET, 28.0, 1.5, 0.0, recent=driving, step_in_task=20)).mandate is None
    still = [(29.55, 1.5)] * 11
    assert advisor("Unwedge").rule(situation(POCKET, 29.55, 1.5, 0.0, recent=still, step_in_task=5)).mandate is None

# -- tier 3 -----------------------------------------------------------------------------------

def test_greedy_moves_toward_the_target_and_turns_to_face_it():
    c = comments("Greedy", situation(HALLWAY, 2.0, 1.5, 0.0, target=(20.0, 1.5)))
    assert max(c, key=c.get) == F[5]
    c = comments("Greedy", situation(ROOM, 10.0, 10.0, 0.0, target=(10.0, 18.0)))
    assert c[L[3]] > c[L[2]] > c[PAUSE] > c[R[3]]


def test_elbow_room_keeps_away_from_a_wall_ahead():
    s = situation(HALLWAY, 29.1, 1.5, 0.0)
    c = comments("ElbowRoom", s)
    assert c[PAUSE] > c[F[0]] > c[F[1]] > c[F[2]]
    assert c[L[3]] == pytest.approx(c[PAUSE])


def test_elbow_room_is_each_outcomes_distance_to_the_nearest_hit_point_as_a_loop_finds_it():
    from shared.perception import scan_points

    s = situation(HALLWAY, 27.5, 0.9, 0.6)  # near a corner, heading into it at an angle
    p, pts = s.pose, scan_points(s.view)
    slow = []
    for o in s.outcomes:  # the outcome in the robot frame, then the nearest end point, one by one
        dx, dy = o.x - p.x, o.y - p.y
        lx, ly = math.cos(p.theta) * dx + math.sin(p.theta) * dy, -math.sin(p.theta) * dx + math.cos(p.theta) * dy
        slow.append(min(math.hypot(x - lx, y - ly) for x, y in pts))
    assert advisor("ElbowRoom").comment(s, s.actions).tolist() == pytest.approx(slow, abs=1e-12)


def test_big_step_prefers_the_longest_move():
    c = comments("BigStep", situation(HALLWAY, 2.0, 1.5, 0.0))
    assert max(c, key=c.get) == F[5] and c[L[0]] == 0.0 and c[F[4]] > c[F[3]]
    assert c[PAUSE] < c[R[3]]  # waiting is no step at all


def test_a_wedged_robot_may_still_turn():
    s = situation(HALLWAY, 29.55, 0.42, -math.pi / 4)  # in the corner, facing it
    vetoes = advisor("AvoidObstacles").rule(s).vetoes
    assert set(F) <= vetoes and not vetoes & set(L + R)


def test_explorer_leaves_where_it_has_been():
    behind = [(x, 1.5) for x in np.linspace(0.5, 10.0, 12)]
    c = comments("Explorer", situation(HALLWAY, 10.0, 1.5, 0.0, recent=behind))
    assert c[F[5]] > c[F[3]] > c[PAUSE] == pytest.approx(c[L[2]])
    assert not advisor("Explorer").comment(situation(HALLWAY, 10.0, 1.5, 0.0), F).any()


def test_go_around_turns_toward_the_roomier_side_when_blocked():
    blocked = situation(HALLWAY, 29.3, 1.0, 0.0)  # 0.3 m ahead; 1.6 m of room on the left, 0.6 m on the right
    c = comments("GoAround", blocked)
    assert c[L[3]] > c[R[3]] and c[L[3]] > c[F[0]]
    open_ahead = situation(HALLWAY, 10.0, 1.0, 0.0)
    assert not advisor("GoAround").comment(open_ahead, open_ahead.actions).any()


def test_region_leaver_leaves_a_dead_end_without_the_target():
    dead_end = np.array([[1.0, 1.5, 2.5]])
    c = comments("RegionLeaver", situation(HALLWAY, 2.0, 1.5, 0.0, target=(25.0, 1.5), regions=dead_end))
    assert max(c, key=c.get) == F[5] and c[F[2]] > c[PAUSE]
    c = comments("RegionLeaver", situation(HALLWAY, 2.0, 1.5, math.pi / 2, target=(25.0, 1.5), regions=dead_end))
    assert c[R[3]] > c[L[3]]  # turn to face out of the region
    s = situation(HALLWAY, 2.0, 1.5, 0.0, target=(1.5, 1.5), regions=dead_end)
    assert not advisor("RegionLeaver").comment(s, s.actions).any()  # the target is here: stay


def test_enter_heads_into_the_region_holding_the_target():
    room = np.array([[12.0, 1.5, 1.5]])
    c = comments("Enter", situation(HALLWAY, 2.0, 1.5, 0.0, target=(12.5, 1.0), regions=room))
    assert max(c, key=c.get) == F[5] and c[F[3]] > c[PAUSE]
    c = comments("Enter", situation(HALLWAY, 2.0, 1.5, math.pi / 2, target=(12.5, 1.0), regions=room))
    assert c[R[3]] > c[L[3]]
    s = situation(HALLWAY, 12.0, 1.5, 0.0, target=(12.5, 1.0), regions=room)
    assert not advisor("Enter").comment(s, s.actions).any()  # already inside


def test_regions_off_the_wire_answer_which_hold_a_point_as_a_fresh_reading_does_request_after_request():
    from services.advisors._regions import holding

    def wire(rows):  # a request's regions, as `situation_for` reads them: read-only, off the bytes
        return np.frombuffer(np.asarray(rows, dtype="<f8").tobytes(), dtype="<f8").reshape(-1, 3)

    first = wire([[0.0, 0.0, 2.0], [1.0, 0.0, 2.0], [9.0, 9.0, 1.0]])
    assert holding(first, 0.9, 0.0).tolist() == [1, 0] and holding(first, 0.9, 0.0).tolist() == [1, 0]
    assert holding(first, 9.2, 9.0).tolist() == [2]
    nxt = wire([[9.0, 9.0, 1.0], [0.0, 0.0, 2.0]])  # the next request's regions: new answers
    assert holding(nxt, 0.9, 0.0).tolist() == [1] and holding(nxt, 9.2, 9.0).tolist() == [0]
    writable = np.array([[0.0, 0.0, 2.0]])
    assert holding(writable, 0.9, 0.0).tolist() == [0]
    writable[0, 0] = 5.0  # a caller's own array may change between questions: never answered from memory
    assert holding(writable, 0.9, 0.0).tolist() == []


def test_tier_three_advisors_comment_on_the_surviving_actions_only():
    s = situation(HALLWAY, 10.0, 1.5, 0.0, recent=[(9.0, 1.5)], regions=np.array([[10.0, 1.5, 2.0]]))
    survivors = [F[5], L[3], PAUSE]
    for name in (e.name for e in CFG.advisors.tier3):
        out = advisor(name).comment(s, survivors)
        assert out.shape == (3,) and np.isfinite(out).all(), name


# -- loading ----------------------------------------------------------------------------------

def test_the_default_config_loads_every_named_advisor():
    tier1, tier3 = load_advisors(Config())
    assert [a.name for a in tier1] == ["Unwedge", "Victory", "AvoidObstacles", "NotOpposite", "Enforcer", "FindAWay", "GetOut"]
    assert [(a.name, w) for a, w in tier3] == [("Greedy", 1.0), ("ElbowRoom", 1.0), ("BigStep", 1.0),
                                               ("Explorer", 1.0), ("GoAround", 1.0), ("RegionLeaver", 1.0),
                                               ("Enter", 1.0)]
    assert all(a.tier == 1 for a in tier1) and all(a.tier == 3 for a, _ in tier3)


def test_the_config_refuses_an_unknown_advisor_or_one_in_the_wrong_tier():
    with pytest.raises(ConfigError, match="advisors.tier3.Wanderlust: unknown advisor 'Wanderlust'"):
        apply_overrides(Config(), ["advisors.tier3=[Greedy, Wanderlust]"])
    with pytest.raises(ConfigError, match="advisors.tier1.Greedy: Greedy is a tier-3 advisor"):
        apply_overrides(Config(), ["advisors.tier1=[Greedy]"])


def test_unwedge_does_not_repeat_a_back_out_move_that_collided_in_place():
    came_from = [(28.0, 1.5)] + [(29.55, 1.5)] * 10
    unwedge = advisor("Unwedge")
    facing_out = situation(POCKET, 29.55, 1.5, math.pi, recent=came_from, step_in_task=20)
    assert unwedge.rule(facing_out).mandate == F[3]
    # the move stopped at once (a wall grazed edge-on): the same view again, but collided
    bumped = dataclasses.replace(facing_out, view=dataclasses.replace(facing_out.view, collided=True, action=F[3]),
                                 previous=F[3])
    mandate = unwedge.rule(bumped).mandate
    assert mandate is not None and mandate.kind in ("left", "right") and mandate.size >= 2  # turn well away


def test_a_robot_touching_a_thin_wall_end_the_laser_passes_by_backs_away_from_it():
    """Hunter list 5, seed 0 (`f47c684`): the body stood touching the end of a wall that points
    at it. The laser's beams pass either side of a wall end-on, so every heading with a forward
    component toward the end showed metres of room, and every move along one stopped at once;
    Unwedge turned between two of them for 7,500 actions (11 targets). A move that collides in
    place touched something within 90 degrees of its heading: once two have, it moves along a
    heading at least 90 degrees from both."""
    world = box_world(10.0, 6.0, extra=[[2.5, 3.0, 9.0, 3.0]])  # a wall whose end points west
    sim = Simulator(world, CFG)
    view = sim.reset("t", Pose(2.5 - CFG.robot.radius_m - 2e-4, 3.0, math.radians(70)))
    unwedge, previous = advisor("Unwedge"), None
    recent = [(view.pose.x, view.pose.y)] * 10
    for step in range(12):
        s = situation_of(view, (8.0, 5.0), CFG, recent=recent[-10:], previous=previous, step_in_task=20 + step)
        previous = unwedge.rule(s).mandate
        assert previous is not None  # wedged all along, so Unwedge decides
        view = sim.act(view.step, previous)
        recent.append((view.pose.x, view.pose.y))
        if math.hypot(view.pose.x - recent[0][0], view.pose.y - recent[0][1]) > 0.3:
            break
    assert math.hypot(view.pose.x - recent[0][0], view.pose.y - recent[0][1]) > 0.3, unwedge.collided_headings
    assert len(unwedge.collided_headings) >= 1  # it learnt from a move that went nowhere


def test_get_out_with_a_committed_escape_keeps_heading_for_its_way_out_once_free():
    from dataclasses import replace

    jitter = [(29.0 + 0.2 * math.cos(k), 1.5 + 0.2 * math.sin(k)) for k in range(12)]
    rule = advisor("GetOut")
    rule.params = replace(rule.params, escape_m=5.0)
    confined = situation(HALLWAY, 29.1, 1.5, math.pi, recent=jitter, step_in_task=20)
    first = rule.rule(confined)
    assert first.mandate == F[5] and rule.escape is not None  # the hallway behind is open: a point 5 m down it
    assert rule.escape[0] == pytest.approx(24.1, abs=0.3)
    # free again (no longer confined), it still heads for the point it committed to
    free = situation(HALLWAY, 26.0, 1.5, math.pi, recent=[(29.0 - k, 1.5) for k in range(12)], step_in_task=21)
    going = rule.rule(free)
    assert going.mandate == F[4] and "getting out" in going.reason  # 1.6 m of the 1.9 m left
    # within a metre of it, the escape is over; so it is when a new target begins
    there = situation(HALLWAY, 24.5, 1.5, math.pi, recent=[(29.0 - k, 1.5) for k in range(12)], step_in_task=23)
    assert rule.rule(there).mandate is None and rule.escape is None
    rule.rule(confined)
    assert rule.escape is not None
    assert rule.rule(situation(HALLWAY, 26.0, 1.5, math.pi, step_in_task=0)).mandate is None and rule.escape is None


# -- what the voters aim at ---------------------------------------------------------------------

def _greedy_favourite(s):
    c = comments("Greedy", s)
    return max(c, key=c.get)


def test_with_a_plan_the_paper_profiles_voters_head_for_the_next_waypoint_not_the_target():
    from services.advisors.panel import voters_situation

    # the target lies straight ahead, the plan's next unvisited waypoint 6 m to the left
    s = situation(ROOM, 10.0, 10.0, 0.0, target=(18.0, 10.0), waypoints=[(4.0, 4.0), (10.0, 16.0)], next_waypoint=1)
    ours = apply_overrides(Config(), ["advisors.voters_aim_at=target"])
    paper = apply_overrides(Config(), ["advisors.voters_aim_at=waypoint"])
    assert voters_situation(s, ours) is s and _greedy_favourite(s) == F[5]
    aimed = voters_situation(s, paper)
    assert aimed.target == (10.0, 16.0) and aimed.view is s.view and aimed.waypoints == s.waypoints
    assert _greedy_favourite(aimed) == L[3]  # turn 90 degrees to face the waypoint


def test_once_every_waypoint_is_visited_the_voters_head_for_the_target_again():
    from services.advisors.panel import voters_situation

    s = situation(ROOM, 10.0, 10.0, 0.0, target=(18.0, 10.0), waypoints=[(10.0, 16.0)], next_waypoint=1)
    assert voters_situation(s, apply_overrides(Config(), ["advisors.voters_aim_at=waypoint"])).target == (18.0, 10.0)


# -- the authors' tier 3 as it runs (advisors.tier3_mode: authors) --------------------------

AUTHORS = apply_overrides(Config(), ["advisors.tier3_mode=authors"])


def _as_the_authors_expect(s):
    from services.advisors.panel import voters_situation

    return voters_situation(s, AUTHORS)


def test_as_the_authors_expect_a_turn_leaves_the_robot_up_to_1_6_m_along_its_new_heading():
    s = _as_the_authors_expect(situation(ROOM, 10.0, 10.0, 0.0))
    turn = s.outcomes[s.actions.index(L[3])]  # 90 degrees left, 10 m of open room that way
    assert (turn.x, turn.y, turn.moved_m) == (pytest.approx(10.0), pytest.approx(11.6), pytest.approx(1.6))
    assert s.outcomes[s.actions.index(F[2])] == situation(ROOM, 10.0, 10.0, 0.0).outcomes[s.actions.index(F[2])]
    near_wall = _as_the_authors_expect(situation(HALLWAY, 10.0, 1.0, 0.0))  # the wall 1 m to the right
    assert near_wall.outcomes[near_wall.actions.index(R[3])].moved_m == pytest.approx(0.6, abs=1e-3)  # body 0.8 m


def test_as_the_authors_expect_greedy_turns_toward_a_target_to_the_side_rather_than_step_past_it():
    s = situation(ROOM, 10.0, 10.0, 0.0, target=(10.0, 18.0))  # the target 8 m to the left
    authors = dict(zip(s.actions, advisor("Greedy").comment(_as_the_authors_expect(s), s.actions)))
    assert max(authors, key=authors.get) == L[3]  # 1.6 m along the new heading: 6.4 m from the target
    assert authors[L[3]] == pytest.approx(-6.4) and authors[PAUSE] == pytest.approx(-8.0)


def test_as_the_authors_expect_only_the_rotation_form_of_a_model_voter_speaks_and_on_every_action():
    from services.advisors._forms import LINEAR, ROTATION, TwoForms

    class Toward(TwoForms):  # minus the distance from each action's end to (10, 18)
        def judge(self, s, actions):
            from services.advisors._forms import toward
            return toward(s, actions, self.form, (10.0, 18.0))

    s = _as_the_authors_expect(situation(ROOM, 10.0, 10.0, 0.0, target=(10.0, 18.0)))
    linear, rotation = type("L", (Toward,), {"form": LINEAR})(), type("R", (Toward,), {"form": ROTATION})()
    assert not linear.comment(s, s.actions).any()
    c = dict(zip(s.actions, rotation.comment(s, s.actions)))
    assert c[F[5]] == pytest.approx(-math.hypot(3.2, 8.0)) and c[L[3]] == pytest.approx(-6.4)
    assert max(c, key=c.get) == L[3]


def test_as_the_authors_expect_go_around_always_leans_toward_the_roomier_half_of_the_scan():
    open_ahead = _as_the_authors_expect(situation(HALLWAY, 10.0, 1.0, 0.0))  # more room on the left
    c = comments("GoAround", open_ahead)
    assert c[L[3]] > c[L[0]] > c[F[0]] == 0.0 > c[R[0]] > c[R[3]]
    assert c[PAUSE] == 0.0


def test_choosing_a_heading_no_turn_is_judged_at_the_point_ahead_and_after_a_turn_pause_stays_put():
    from services.advisors.panel import voters_situation

    alternate = apply_overrides(Config(), ["advisors.tier3_mode=alternate"])
    after_move = voters_situation(situation(ROOM, 10.0, 10.0, 0.0, previous=F[3]), alternate)
    pause = after_move.outcomes[after_move.actions.index(PAUSE)]
    assert (pause.x, pause.y) == (pytest.approx(11.6), pytest.approx(10.0))  # rotation by 0, 1.6 m ahead
    after_turn = voters_situation(situation(ROOM, 10.0, 10.0, 0.0, previous=L[1]), alternate)
    pause = after_turn.outcomes[after_turn.actions.index(PAUSE)]
    assert (pause.x, pause.y, pause.moved_m) == (10.0, 10.0, 0.0)  # choosing a move: pause is no move


def _office_door_world():
    """GCWorld's office door (list 4's (84, 25), moved to the origin): a 0.37 m thick wall with a
    0.836 m doorway, whose left jamb is the end of a partition running on down into the office."""
    left = [[0, 6.184, 3.546, 6.184], [3.546, 6.184, 3.546, 6.554], [3.546, 6.554, 0, 6.554]]
    right = [[4.382, 6.184, 10, 6.184], [4.382, 6.554, 4.382, 6.184], [10, 6.554, 4.382, 6.554]]
    partition = [[3.126, 2.04, 3.126, 6.184], [3.546, 2.04, 3.546, 6.184], [3.126, 2.04, 3.546, 2.04]]
    return box_world(10.0, 10.0, extra=left + right + partition)


def test_a_robot_in_an_office_doorway_barely_wider_than_it_goes_through_on_the_heading_that_runs_free():
    # the body is 0.8 m wide, the door 0.836 m; the turns allow headings 5 degrees apart from the
    # start heading, here 0.53 degrees past straight down. Straight on, the body slides into the
    # partition within half a metre; 4.47 degrees the other way it clears both jambs. Aiming
    # always at the heading nearest the target's bearing, Victory turned back into the partition
    # and the robot stayed wedged for 750 actions; it now keeps to the heading that runs free
    world, cfg = _office_door_world(), Config()
    sim = Simulator(world, cfg)
    view = sim.reset("t", Pose(3.95, 6.57, -math.pi / 2 - 0.0092))
    target, victory = (4.0, 3.0), advisor_class("Victory")()
    for _ in range(40):
        if math.hypot(view.pose.x - target[0], view.pose.y - target[1]) <= cfg.navigation.reached_within_m:
            break
        ruling = victory.rule(situation_of(view, target, cfg))
        assert ruling.mandate is not None, ruling.reason
        view = sim.act(view.step, ruling.mandate)
    assert math.hypot(view.pose.x - target[0], view.pose.y - target[1]) <= cfg.navigation.reached_within_m


def test_a_robot_confined_at_the_end_of_a_pocket_turns_right_four_quarters_then_retraces_its_trail_out():
    """The authors' GetOut (`retrace`, the paper profile's): confined, four quarter turns right,
    then back along its own trail to the first position its last four views do not see. Driven
    here in the simulator by the paper profile's rules before it (AvoidObstacles' laser rule,
    NotOpposite), with no plan and the target out of sight, so GetOut is what decides."""
    from services.arbiter.core import Arbiter
    from shared.config import load_config

    cfg = load_config(None, ["robot.body_width_m=0.2", "advisors.tier1=[{name: AvoidObstacles, params: {rule: laser}},"
                             " NotOpposite, {name: GetOut, params: {retrace: true, retrace_decisions: 60}}]"], "paper")
    tier1, _ = load_advisors(cfg)
    # came along the lower lane, turned up at x = 19.5 and drove to the pocket's end
    trail = [(5.0 + 0.5 * k, 0.5) for k in range(30)] + [(19.5, 1.0), (19.5, 1.5)] + \
            [(20.0 + 0.5 * k, 1.5) for k in range(19)]
    trail += [trail[-1]] * 10  # and stood there, confined
    sim = Simulator(POCKET, cfg)
    view, previous = sim.reset("t", Pose(*trail[-1], 0.0)), None
    taken = []
    for k in range(60):
        s = situation_of(view, (2.0, 2.5), cfg, previous=previous, recent=trail, step_in_task=100 + k)
        rulings = []
        for rule in tier1:
            s.vetoed = frozenset().union(*(r.vetoes for _, r in rulings))
            rulings.append((rule.name, rule.rule(s)))
        d = Arbiter(0).resolve(s.actions, rulings, [], len(cfg.actions.rotate_rad) - 1)
        if d.tier != 1:
            break  # GetOut is done: the vote would take over
        assert d.advisor == "GetOut"
        taken.append(d.action)
        view, previous = sim.act(view.step, d.action), d.action
        trail.append((view.pose.x, view.pose.y))
    assert taken[:4] == [R[3]] * 4  # confined: the authors' four quarter turns right
    assert taken[4:] and all(a.kind != "pause" for a in taken[4:]) and len(taken) < 60  # and then it was done
    assert view.pose.x < 20.0 and not view.collided  # out of the pocket, back where its trail is out of sight
    assert math.hypot(view.pose.x - 19.5, view.pose.y - 1.0) < 1.5


def _drive_get_out_at_the_pocket_end(yields: bool, decisions: int) -> list:
    """GetOut's rulings, decision after decision, for a robot confined at the pocket's end whose
    retrace is given up after two decisions (it gets nowhere); where GetOut has no mandate the
    robot pauses (the vote's action is not what is tested here)."""
    from shared.config import load_config

    cfg = load_config(None, ["robot.body_width_m=0.2", "advisors.tier1=[{name: GetOut, params: {retrace: true, "
                             f"retrace_decisions: 2, retrace_yields: {str(yields).lower()}}}}}]"], "paper")
    (get_out,), _ = load_advisors(cfg)
    trail = [(20.0 + 0.5 * k, 1.5) for k in range(19)] + [(29.0, 1.5)] * 10
    sim = Simulator(POCKET, cfg)
    view, previous, out = sim.reset("t", Pose(29.0, 1.5, 0.0)), None, []
    for k in range(decisions):
        ruling = get_out.rule(situation_of(view, (2.0, 2.5), cfg, previous=previous, recent=trail[-100:],
                                           step_in_task=100 + k))
        out.append(ruling)
        previous = ruling.mandate or PAUSE
        view = sim.act(view.step, previous)
        trail.append((view.pose.x, view.pose.y))
    return out


def test_a_retrace_that_got_the_robot_nowhere_leaves_the_next_decisions_to_the_other_rules():
    rulings = _drive_get_out_at_the_pocket_end(yields=True, decisions=30)
    kinds = ["-" if r.mandate is None else r.reason.split(":")[0] for r in rulings]
    assert kinds[:4] == ["confined"] * 4 and kinds[4].startswith("retracing")
    quiet = kinds.index("-")
    assert quiet <= 7  # the retrace is given up after its two decisions, the robot still at the pocket's end
    window = 10  # the confinement window (confined_decisions; confined_every is not set here)
    assert kinds[quiet:quiet + window] == ["-"] * window  # one whole window left to the others
    assert kinds[quiet + window] == "confined"  # and then, still confined, GetOut begins again
    # the authors' retrace begins again at once: four quarter turns right after the retrace
    kinds = ["-" if r.mandate is None else r.reason.split(":")[0] for r in
             _drive_get_out_at_the_pocket_end(yields=False, decisions=12)]
    assert "-" not in kinds and kinds.count("confined") == 8


def test_a_robot_that_wandered_round_one_spot_for_a_whole_task_still_has_the_way_it_came():
    """GetOut's retrace keeps the trail with its loops erased: hundreds of decisions of jitter
    round the pocket's end (each request carries only the last positions) leave the way in."""
    from dataclasses import replace

    rule = advisor("GetOut")
    rule.params = replace(rule.params, retrace=True)
    way_in = [(20.0 + 0.5 * k, 1.5) for k in range(19)]  # to (29.0, 1.5)
    rng = np.random.default_rng(3)
    jitter = [(29.0 + 0.3 * math.cos(a), 1.5 + 0.3 * math.sin(a)) for a in rng.uniform(0, 2 * math.pi, 600)]
    path = way_in + jitter
    sim = Simulator(POCKET, CFG)
    view = sim.reset("t", Pose(29.0, 1.5, 0.0))
    for step in range(0, len(path), 50):  # asked now and then, each time with its last 100 positions
        rule._remember(situation_of(dataclasses.replace(view, step=step), (2.0, 2.5), CFG,
                                    recent=path[max(0, step - 99):step + 1]))
    trail = np.asarray(rule.trail)
    assert len(trail) < 40  # not 400 positions of one spot
    assert trail[0] == pytest.approx((20.0, 1.5))  # the way in is all there, from its first position
    assert np.hypot(*(trail[-1] - (29.0, 1.5))) < 0.45


def test_late_in_a_long_task_the_authors_get_out_waits_longer_before_it_calls_the_robot_confined():
    from dataclasses import replace

    rule = advisor("GetOut")
    rule.params = replace(rule.params, confined_every=50)  # the authors' 10 + positions / 50
    still = [(29.0 + 0.05 * math.cos(k), 1.5) for k in range(12)]
    assert rule.confined(situation(HALLWAY, 29.0, 1.5, 0.0, recent=still, step_in_task=40))  # 10 decisions
    assert not rule.confined(situation(HALLWAY, 29.0, 1.5, 0.0, recent=still, step_in_task=150))  # 13: too few
    assert rule.confined(situation(HALLWAY, 29.0, 1.5, 0.0, recent=still * 2, step_in_task=150))
    assert advisor_class("GetOut").recent_needed(rule.params) >= 10 + 1500 // 50  # the requests carry enough
