"""GoAround (tier 3): when blocked ahead, turn toward the side with more room.

Blocked: the body has less than 0.5 m ahead. Each turn then scores the body's free distance in
its new heading (a heading outside the laser's arc scores 0); other actions score 0. When not
blocked the advisor has no opinion (all 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Situation, Voter
from .registry import register
from ._steer import free_toward, in_field, turn_angle


@register("GoAround")
class GoAround(Voter):
    @dataclass
    class Params:
        blocked_m: float = doc("blocked: the body has less than this free distance ahead", gt=0,
                               default=0.5)

    def comment(self, s: Situation, actions) -> np.ndarray:
        out = np.zeros(len(actions))
        if float(free_toward(s, [0.0])[0]) >= self.params.blocked_m:
            return out
        turns = [k for k, a in enumerate(actions) if a.kind in ("left", "right")
                 and in_field(s, turn_angle(s, a))]
        if turns:
            out[turns] = free_toward(s, [turn_angle(s, actions[k]) for k in turns])
        return out
