"""Victory (tier 1): the target is in sight and reachable, so go to it."""

from __future__ import annotations

from .base import Advisor, Ruling, Situation, register
from ._steer import head_for, visible


@register("Victory")
class Victory(Advisor):
    tier = 1

    def rule(self, s: Situation) -> Ruling:
        if s.target_distance() > s.config.advisors.victory_within_m:
            return Ruling()
        seen, b, dist = visible(s, s.target)
        if not seen:
            return Ruling()
        action, why = head_for(s, b, dist)
        return Ruling(mandate=action, reason=f"target in sight: {why}") if action else Ruling()
