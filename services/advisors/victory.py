"""Victory (tier 1): the target is in sight and reachable, so go to it."""

from __future__ import annotations

from dataclasses import dataclass

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import head_for, visible


@register("Victory")
class Victory(Rule):
    @dataclass
    class Params:
        within_m: float = doc("the target is 'in sight and reachable' within this distance", gt=0,
                              default=25.0)
        reach_slack_m: float = doc("in sight and reachable: the body's free run toward the target gets this close "
                                   "to it", ge=0, default=0.3)

    def rule(self, s: Situation) -> Ruling:
        if s.target_distance() > self.params.within_m:
            return Ruling()
        seen, b, dist = visible(s, s.target, self.params.reach_slack_m)
        if not seen:
            return Ruling()
        action, why = head_for(s, b, dist)
        return Ruling(mandate=action, reason=f"target in sight: {why}") if action else Ruling()
