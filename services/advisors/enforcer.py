"""Enforcer (tier 1): the plan's next unvisited waypoint is in sight, so go to it.

When one of the few waypoints after it is in sight too, it goes to the farthest such one: the
plan interleaves region centres, edge endpoints and midpoints about a metre apart, and a robot
that stops at each of them travels in 0.8 m steps.
"""

from __future__ import annotations

import math

from .base import Advisor, Ruling, Situation, register
from ._steer import head_for, visible

SKIP_AHEAD = 8  # how many waypoints past the next one may be headed for directly


@register("Enforcer")
class Enforcer(Advisor):
    tier = 1

    def rule(self, s: Situation) -> Ruling:
        p, within = s.pose, s.config.advisors.waypoint_visited_m
        k = max(0, s.next_waypoint)
        while k < len(s.waypoints) and math.hypot(s.waypoints[k][0] - p.x, s.waypoints[k][1] - p.y) <= within:
            k += 1
        if k >= len(s.waypoints):
            return Ruling()
        # the farthest of the next few waypoints in sight (a plan's waypoints lie about 1 m apart)
        for j in range(min(len(s.waypoints), k + SKIP_AHEAD) - 1, k - 1, -1):
            seen, b, dist = visible(s, s.waypoints[j])
            if seen:
                action, why = head_for(s, b, dist)
                if action is not None:
                    return Ruling(mandate=action, reason=f"waypoint {j} in sight: {why}")
        return Ruling()
