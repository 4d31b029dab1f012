"""FindAWay (tier 1): when neither the target nor the plan's next waypoint is in sight, find a
way to it through what the robot has seen, and take the action that gets furthest along it.

The authors' code has a FindAWay rescue for local exploration; this one works on the robot's
own sensed occupancy (`SensedMap`: cells its laser crossed or hit, never the true map). Unseen
cells are allowed at a cost, so a way may lead into what the robot has not looked at yet; it
never leads through a known wall. The goal is the first unvisited waypoint of the plan, or the
target once the plan is done (or when there is none).

From the cost to go toward the goal (a `CostField`), every action is judged by where it would
leave the robot: a forward move where the body stops in this view, a turn where the body would
stop after it and one forward move in the new heading (the authors' "turn, then look ahead").
The action whose end costs least wins, if it gains anything, of those the rules before it left
standing: a mandate of a vetoed one is lost to the vote (GCWorld list 2, seed 0: the way ran
3.2 m south, AvoidObstacles struck the 3.2 m move while the 1.6 m one gained too, and the vote
took the robot back east into the dead end it had just left, twice). When only vetoed actions
gain, it leaves the decision to the vote, as before. When none gains, the way is too
tight for the body just ahead (a doorway narrower than the body, which the routes' clearance
could not know): the spot is marked in the sensed map and every later way goes around it. The
marks are forgotten when they close every way, and when the robot has got no nearer its target
for `forget_after` decisions since a spot was marked during the target (a doorway met at a bad
angle, marked, and then the target sought round the floor).

The field is recomputed when the goal changes, when the robot nears the window's edge, when walls
seen since cross the way just ahead, or after `replan_decisions` decisions (also how long a goal
with no way to it waits before it is looked for again: a waypoint with none is skipped for that
long, and the target's way kept meanwhile); the schedule depends only on what the robot saw and
did, so runs repeat exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.messages import Action
from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import bearing, free_toward, in_field, turn_angle

def goal_of(s: Situation) -> tuple[tuple[float, float], str]:
    """The first unvisited waypoint (as Enforcer counts them), else the target."""
    p, within = s.pose, s.waypoint_visited_m
    k = max(0, s.next_waypoint)
    while k < len(s.waypoints) and math.hypot(s.waypoints[k][0] - p.x, s.waypoints[k][1] - p.y) <= within:
        k += 1
    if k < len(s.waypoints):
        return tuple(s.waypoints[k]), f"waypoint {k}"
    return tuple(s.target), "the target"


@register("FindAWay")
class FindAWay(Rule):
    @dataclass
    class Params:
        replan_decisions: int = doc("recompute the way through the sensed map at least this often (decisions); "
                                    "also how long a goal with no way to it waits before it is looked for again",
                                    ge=1, default=40)
        gain_m: float = doc("an action must bring the robot at least this much closer (cost to go, metres)", ge=0,
                            default=0.05)
        turn_cost: float = doc("cost to go added per radian turned, so that of two equally good ends the straighter "
                               "wins (metres per radian)", ge=0, default=0.05)
        probe_m: float = doc("how far down the way the spot that is too tight is marked", ge=0, default=0.6)
        block_radius_m: float = doc("radius of the spot marked too tight in the sensed map", gt=0,
                                    default=0.2)
        cycle_decisions: int = doc("a pose seen three times within this many decisions is a cycle", ge=1,
                                   default=20)
        fresh_hits_decisions: int = doc("walls newly seen across the way ahead recompute the way at most this "
                                        "often (decisions; four times less often for a big field)", ge=1,
                                        default=4)
        wide_margin_m: float = doc("the second search window's margin around both ends, before the whole map",
                                   gt=0, default=20.0)
        whole_every: int = doc("decisions between whole-map searches for one goal (they are the costly ones)",
                               ge=1, default=100)
        big_field_cells: int = doc("a field of this many cells is a big one", ge=1, default=150_000)
        ahead_check_m: float = doc("how far down the way newly seen walls are looked for", ge=0, default=3.0)
        commit_heading_rad: float = doc("after its turn was taken, the robot goes on along it when its heading is "
                                        "within this of the one turned to (turn noise: 3 stds of 0.03 rad)",
                                        ge=0, le=math.pi, default=0.1)
        forget_after: int = doc("when the way to the target has not got shorter than its best by forget_gain_m for "
                                "this many decisions, and spots were marked too tight during this target, the marks "
                                "are forgotten and the way looked for again (0: never)", ge=0, default=150)
        forget_gain_m: float = doc("... by this much (metres of cost to go)", ge=0, default=1.0)

    def __init__(self, params=None):
        super().__init__(params)
        self.field = None
        self.goal: tuple[float, float] | None = None
        self.planned_step = -(10 ** 9)
        self.stale = True
        self.whole_at: dict[tuple[float, float], int] = {}  # when each goal was last looked for everywhere
        self.intent: tuple[int, float, Action] | None = None  # (step, heading, turn) a turn was mandated for
        self.poses: dict[tuple[int, int, int], int] = {}  # how often each pose recurred (cycles)
        self.history: list[tuple[int, int, int]] = []
        self.blocks = 0  # the sensed map's count of marked spots when the field was made
        self.no_way: dict[tuple[float, float], int] = {}  # waypoints found with no way to them, and when
        self.no_way_target: tuple[float, float] | None = None  # the target those waypoints belong to
        # the target's shortest way to go so far, when it was, and the sensed map's marks when the target began
        self.best_to_go, self.best_step, self.blocks_begun = math.inf, 0, 0

    def _refresh(self, s: Situation, goal) -> None:
        p, step, sensed = s.pose, s.view.step, s.sensed
        age = step - self.planned_step
        stale = (self.stale or goal != self.goal or age < 0 or age >= self.params.replan_decisions
                 or sensed.blocks != self.blocks)  # a spot marked too tight since (here or by Unwedge)
        if not stale and self.field is not None and not self.field.covers(p.x, p.y, 2.0):
            stale = True
        big = self.field is not None and self.field.dist.size > self.params.big_field_cells
        if not stale and self.field is not None and age >= self.params.fresh_hits_decisions * (4 if big else 1):
            # walls seen since may close the way just ahead (a way through unseen space often is)
            way = self.field.downhill((p.x, p.y), limit=int(self.params.ahead_check_m / sensed.cell))
            stale = not sensed.clear_along(way[3:])
        if stale:
            self.blocks = sensed.blocks
            self.field = self._search(s, goal, self.field if goal == self.goal else None)
            self.goal, self.planned_step, self.stale = goal, step, False

    def _search(self, s: Situation, goal, old):
        """The cost field toward `goal`: in the window around both ends, then a wider one, then
        (at most once every `whole_every` decisions for a goal, it is the costly one) the whole map.
        Between whole-map searches an earlier field for the same goal is kept."""
        p, step, sensed = s.pose, s.view.step, s.sensed
        within = 0.8 * s.reached_within_m if goal == tuple(s.target) else 0.5
        field = sensed.cost_to_go((p.x, p.y), goal, within)
        if field is None:
            field = sensed.cost_to_go((p.x, p.y), goal, within, margin_m=self.params.wide_margin_m)
        if field is not None:
            return field
        if step - self.whole_at.get(goal, -(10 ** 9)) < self.params.whole_every:
            return old
        self.whole_at[goal] = step
        field = sensed.cost_to_go((p.x, p.y), goal, within, whole=True)
        if field is None and sensed.blocked.any():
            # the tight spots marked so far close every way: one of them may have been a
            # doorway taken at a bad angle, so forget them and look again
            sensed.forget_blocks()
            field = sensed.cost_to_go((p.x, p.y), goal, within, whole=True)
        return field

    def _forget(self, s: Situation, to_go: float) -> bool:
        """A robot that wanders: the way to the target has not got shorter for `forget_after`
        decisions, and the spots marked too tight during this target may have closed its short
        way (a doorway taken at a bad angle; GCWorld list 4, seed 0: a target 10 m away, 495 m of
        travel round the rooms after the door was marked). Forget the marks, as `_search` does
        when they close every way, and look again; the door is then tried from another side."""
        step, sensed = s.view.step, s.sensed
        if to_go < self.best_to_go - self.params.forget_gain_m:
            self.best_to_go, self.best_step = to_go, step
            return False
        if not (0 < self.params.forget_after <= step - self.best_step) or sensed.blocks <= self.blocks_begun \
                or not sensed.blocked.any():
            return False
        sensed.forget_blocks()
        sensed.blocks += 1  # the ways may have changed: every field made before is stale
        self.best_to_go, self.best_step, self.blocks_begun, self.stale = math.inf, step, sensed.blocks, True
        return True

    def _cycling(self, s: Situation) -> bool:
        """Whether this pose already recurred twice in the last `cycle_decisions` decisions."""
        p = s.pose
        key = (round(p.x * 100), round(p.y * 100), round(p.theta * 100))
        self.history.append(key)
        self.poses[key] = self.poses.get(key, 0) + 1
        if len(self.history) > self.params.cycle_decisions:
            old = self.history.pop(0)
            self.poses[old] -= 1
            if not self.poses[old]:
                del self.poses[old]
        return self.poses[key] >= 3

    def _block_ahead(self, s: Situation, field) -> None:
        p = s.pose
        way = field.downhill((p.x, p.y), limit=int(self.params.probe_m / s.sensed.cell) + 2)
        if way:
            s.sensed.block(way[-1][0], way[-1][1], self.params.block_radius_m)
        self.stale = True
        self.history.clear()
        self.poses.clear()

    def rule(self, s: Situation) -> Ruling:
        if s.sensed is None:
            return Ruling()
        goal, what = goal_of(s)
        target, step = tuple(s.target), s.view.step
        if self.no_way_target != target:
            self.no_way, self.no_way_target = {}, target
            self.best_to_go, self.best_step, self.blocks_begun = math.inf, step, s.sensed.blocks
        if goal != target and 0 <= step - self.no_way.get(goal, -(10 ** 9)) < self.params.replan_decisions:
            goal, what = target, "the target"  # that waypoint had no way lately: keep to the target's
        self._refresh(s, goal)
        if self.field is None and goal != target:  # no way to the waypoint: head for the target
            self.no_way[goal] = step  # and look for one again only after replan_decisions decisions,
            goal, what = target, "the target"  # so the target's way is kept meanwhile, not redone each time
            self._refresh(s, goal)
        field = self.field
        if field is None:
            return Ruling(reason=f"no way to {what} through what the robot has seen")
        p = s.pose
        if self._cycling(s):
            self._block_ahead(s, field)
            return Ruling(reason=f"going round in circles on the way to {what}: marked the spot, routing around")
        lengths = [float(v) for v in s.body.forward_m]
        margin = s.body.move_margin_m
        turns = [a for a in s.actions if a.kind in ("left", "right")]
        headings = [0.0] + [turn_angle(s, a) for a in turns]
        seen = [h for h in headings if in_field(s, h)]
        room = dict(zip(seen, free_toward(s, seen).tolist())) if seen else {}
        # where each action would leave the robot: (action, rel, first end, ends); plain floats,
        # the same operations element by element as on arrays, a few dozen of them
        ends, xs, ys = [], [p.x], [p.y]
        for a in s.actions:
            if a.kind == "forward":
                rel, along = 0.0, [min(lengths[a.size], max(0.0, room.get(0.0, 0.0) - margin))]
            elif a.kind in ("left", "right") and turn_angle(s, a) in room:
                rel = turn_angle(s, a)
                reach = max(0.0, room[rel] - margin)
                along = [min(v, reach) for v in lengths]
            else:
                continue
            if not any(v > 1e-3 for v in along):
                continue
            th = p.theta + rel
            c, sn = math.cos(th), math.sin(th)
            ends.append((a, rel, len(xs), len(along)))
            xs += [p.x + v * c for v in along]
            ys += [p.y + v * sn for v in along]
        # one look-up in the field for the robot's cell and every end (the same values one at a time)
        costs = field.at(np.array(xs), np.array(ys)).tolist()
        here = costs[0]
        if goal == target and self._forget(s, here):
            return Ruling(reason=f"no nearer {what} in {self.params.forget_after} decisions since spots were "
                                 "marked too tight: forgot the marks, looking for the way again")
        # the best action, and the best of those the rules before this one left standing (a
        # mandate of a vetoed action would be lost to the vote)
        best, best_value, best_end = None, here - self.params.gain_m, None
        any_gain = False
        for a, rel, at, n in ends:
            extra = self.params.turn_cost * abs(rel)
            values = [v + extra for v in costs[at:at + n]]
            k = values.index(min(values))  # the first of the cheapest, as argmin takes it
            if values[k] < here - self.params.gain_m - 1e-9:
                any_gain = True
            if a not in s.vetoed and values[k] < best_value - 1e-9:
                best, best_value, best_end = a, values[k], (xs[at + k], ys[at + k])
        # the turn it mandated was taken (an exact turn lands on the heading to the last bit; a
        # noisy one near it: without the tolerance, every turn under turn noise was followed by
        # 5-degree corrections chasing the noise, 761 of them in a GCWorld run)
        committed = self.intent is not None and self.intent[0] == s.view.step - 1 and s.previous == self.intent[2] \
            and abs(bearing(0.0, 0.0, p.theta, (math.cos(self.intent[1]), math.sin(self.intent[1])))) \
            <= self.params.commit_heading_rad
        self.intent = None
        if committed and (best is None or best.kind != "forward"):
            # the last decision turned to go this way: go, if the view lets the body gain at all
            fwd = [a for a in s.actions if a.kind == "forward" and a not in s.vetoed]
            ends = [(a, min(lengths[a.size], max(0.0, room.get(0.0, 0.0) - s.body.move_margin_m))) for a in fwd]
            gains = [(float(field.at(p.x + d * math.cos(p.theta), p.y + d * math.sin(p.theta))[0]), a)
                     for a, d in ends if d > 1e-3]
            if gains and min(gains, key=lambda g: g[0])[0] < here - 1e-9:
                value, a = min(gains, key=lambda g: (g[0], g[1].size))
                return Ruling(mandate=a, reason=f"way to {what}: on along the turn, {here:.1f} -> {value:.1f} to go")
        if best is not None:
            if best.kind in ("left", "right"):
                self.intent = (s.view.step, p.theta + turn_angle(s, best), best)
            return Ruling(mandate=best, reason=f"way to {what}: {here:.1f} -> {best_value:.1f} to go, "
                                                f"via ({best_end[0]:.1f}, {best_end[1]:.1f})")
        if any_gain:  # only vetoed moves gain (a longer move than the margins allow): no spot to mark
            return Ruling(reason=f"the way to {what}: every action that gains is vetoed")
        # nothing gains: the way is too tight for the body just ahead, or lies behind the robot
        way = field.downhill((p.x, p.y), limit=int(self.params.probe_m / s.sensed.cell) + 2)
        if not way:  # a field kept from elsewhere does not reach the robot: look again next time
            self.stale = True
            return Ruling(reason=f"the way to {what} does not start here")
        b = bearing(p.x, p.y, p.theta, way[-1])
        if len(way) > 2 and in_field(s, b):
            self._block_ahead(s, field)
            return Ruling(reason=f"the way to {what} is too tight for the body here: marked, routing around")
        if abs(b) > min(s.body.rotate_rad):
            standing = [a for a in turns if a not in s.vetoed] or turns
            turn = min(standing, key=lambda a: (abs(bearing(0.0, 0.0, turn_angle(s, a), (math.cos(b), math.sin(b)))),
                                                a.kind, a.size))
            return Ruling(mandate=turn, reason=f"turn to the way to {what} ({math.degrees(b):+.0f} deg)")
        return Ruling(reason=f"the way to {what} gains nothing from here")
