"""Enforcer (tier 1): the plan's next unvisited waypoint is in sight, so go to it."""

from __future__ import annotations

import math

from .base import Advisor, Ruling, Situation, register
from ._steer import head_for, visible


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
        seen, b, dist = visible(s, s.waypoints[k])
        if not seen:
            return Ruling()
        action, why = head_for(s, b, dist)
        return Ruling(mandate=action, reason=f"waypoint {k} in sight: {why}") if action else Ruling()
