"""BehindYou (tier 1): the plan's next waypoint was just passed, so turn back toward it (the
authors' catalogue: "waypoint just passed: turn 90 degrees").

Just passed: the first unvisited waypoint (as Enforcer counts them: within
`advisors.waypoint_visited_m` is visited) lies within `within_m` of the robot and at least
`behind_rad` off its heading. Enforcer cannot head for it there (it is out of sight or nearly
so), and the vote would leave it behind. The rule mandates the turn toward it whose size is
nearest `turn_rad` (or the waypoint's bearing, if that is smaller); once the waypoint is in
front again, Enforcer takes over.

How it ends: it turns back toward one waypoint at most `turns_per_waypoint` times per target
(counted when the turn is carried out), so a waypoint it cannot reach does not keep it spinning.
Like every mandate, its turn never decides when an earlier rule vetoed it (NotOpposite after
a turn the other way, AvoidObstacles at a wall): the panel passes over a vetoed mandate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._budget import Budget
from ._steer import bearing, next_unvisited


@register("BehindYou")
class BehindYou(Rule):
    @dataclass
    class Params:
        within_m: float = doc("the next waypoint counts as just passed within this distance ...", gt=0, default=2.0)
        behind_rad: float = doc("... and at least this far off the heading (90 degrees: behind the robot's side-to-side "
                                "line)", gt=0, le=math.pi, default=math.pi / 2)
        turn_rad: float = doc("turn toward it by the rotation nearest this size (authors' code: 90 degrees)", gt=0,
                              le=math.pi, default=math.pi / 2)
        turns_per_waypoint: int = doc("turn back toward one waypoint at most this many times per target", ge=1,
                                      default=1)

    def __init__(self, params=None):
        super().__init__(params)
        self.budget = Budget()

    def rule(self, s: Situation) -> Ruling:
        self.budget.update(s)
        p, k = s.pose, next_unvisited(s)
        if k >= len(s.waypoints):
            return Ruling()
        w = s.waypoints[k]
        dist, b = math.hypot(w[0] - p.x, w[1] - p.y), bearing(p.x, p.y, p.theta, w)
        key = (k, round(w[0], 3), round(w[1], 3))
        if dist > self.params.within_m or abs(b) < self.params.behind_rad or not self.budget.left(
                key, self.params.turns_per_waypoint):
            return Ruling()
        kind = "left" if b >= 0 else "right"
        turns = [a for a in s.actions if a.kind == kind]
        if not turns:
            return Ruling()
        want = min(self.params.turn_rad, abs(b))
        action = min(turns, key=lambda a: abs(s.body.rotate_rad[a.size] - want))
        self.budget.spend(key, action)
        return Ruling(mandate=action, reason=f"waypoint {k} just passed: {dist:.1f} m away, {math.degrees(b):+.0f} deg "
                                             f"off the heading; turn {kind} {math.degrees(s.body.rotate_rad[action.size]):.0f} deg")
