"""Enforcer (tier 1): the plan's next unvisited waypoint is in sight, so go to it.

When one of the few waypoints after it is in sight too, it goes to the farthest such one: the
plan interleaves region centres, edge endpoints and midpoints about a metre apart, and a robot
that stops at each of them travels in 0.8 m steps.
"""

from __future__ import annotations

from dataclasses import dataclass

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import head_for, look_toward, next_unvisited, visible


@register("Enforcer")
class Enforcer(Rule):
    @dataclass
    class Params:
        skip_ahead: int = doc("how many waypoints past the next one may be headed for directly", ge=0, default=8)
        reach_slack_m: float = doc("a waypoint is in sight and reachable when the body's free run toward it gets "
                                   "this close to it", ge=0, default=0.3)

    def rule(self, s: Situation) -> Ruling:
        k = next_unvisited(s)
        if k >= len(s.waypoints):
            return Ruling()
        # the farthest of the next few waypoints in sight (a plan's waypoints lie about 1 m apart)
        ahead = range(min(len(s.waypoints), k + self.params.skip_ahead) - 1, k - 1, -1)
        look_toward(s, [s.waypoints[j] for j in ahead])
        for j in ahead:
            seen, b, dist = visible(s, s.waypoints[j], self.params.reach_slack_m)
            if seen:
                action, why = head_for(s, b, dist)
                if action is not None:
                    return Ruling(mandate=action, reason=f"waypoint {j} in sight: {why}")
        return Ruling()
