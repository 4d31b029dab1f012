"""NotOpposite (tier 1): do not undo the previous turn (veto every turn the other way)."""

from __future__ import annotations

from .base import Rule, Ruling, Situation
from .registry import register

OPPOSITE = {"left": "right", "right": "left"}


@register("NotOpposite")
class NotOpposite(Rule):
    def rule(self, s: Situation) -> Ruling:
        if s.previous is None or s.previous.kind not in OPPOSITE:
            return Ruling()
        other = OPPOSITE[s.previous.kind]
        return Ruling(vetoes=frozenset(a for a in s.actions if a.kind == other),
                      reason=f"the last action turned {s.previous.kind}")
