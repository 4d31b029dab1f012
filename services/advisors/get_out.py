"""GetOut (tier 1): a robot confined to 1 m for its last decisions heads for open space.

Confined: the last `confined_decisions` positions all lie within 1 m of their mean. The
advisor then mandates a turn toward the most open direction in view (largest free distance for
the body); when that direction is straight ahead it mandates the longest unblocked forward move
instead (so it does not turn forever in place), and when nothing in view is open it turns 90
degrees to look elsewhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import free_toward, in_field, outcome_of, turn_angle


@register("GetOut")
class GetOut(Rule):
    @dataclass
    class Params:
        confined_decisions: int = doc("confined when the last this-many positions stay within confined_m of their "
                                      "mean (0 = never)", ge=0, default=10)
        confined_m: float = doc("... within this distance", ge=0, default=1.0)
        open_m: float = doc("a direction with less free distance than this is not a way out", ge=0, default=0.5)

    @classmethod
    def recent_needed(cls, params) -> int:
        return params.confined_decisions

    def confined(self, s: Situation) -> bool:
        n = self.params.confined_decisions
        if n <= 0 or len(s.recent) < n:
            return False
        pts = np.asarray(s.recent[-n:], dtype=np.float64)
        return bool((np.hypot(*(pts - pts.mean(axis=0)).T) <= self.params.confined_m).all())

    def rule(self, s: Situation) -> Ruling:
        if not self.confined(s):
            return Ruling()
        turns = [a for a in s.actions if a.kind in ("left", "right")]
        seen = [a for a in turns if in_field(s, turn_angle(s, a))]
        room = free_toward(s, [0.0] + [turn_angle(s, a) for a in seen])
        ahead, turned = float(room[0]), room[1:]
        best = int(np.argmax(turned)) if len(seen) else -1
        forwards = [a for a in s.actions if a.kind == "forward" and outcome_of(s, a).moved_m > 0.0]
        if ahead >= self.params.open_m and (best < 0 or ahead >= turned[best]) and forwards:
            action = max(forwards, key=lambda a: outcome_of(s, a).moved_m)
            return Ruling(mandate=action, reason=f"confined: open ahead ({ahead:.1f} m)")
        if best >= 0 and turned[best] >= self.params.open_m:
            return Ruling(mandate=seen[best], reason=f"confined: turn toward {turned[best]:.1f} m of room")
        if not turns:
            return Ruling()
        quarter = min(turns, key=lambda a: (abs(abs(turn_angle(s, a)) - math.pi / 2),
                                            -float(free_toward(s, [turn_angle(s, a)])[0]), a.kind))
        return Ruling(mandate=quarter, reason="confined and nothing open in view: turn 90 degrees")
