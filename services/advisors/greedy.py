"""Greedy (tier 3): get closer to the target; a turn or pause also scores for facing it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Situation, Voter
from .registry import register
from ._steer import bearing, outcomes_for


@register("Greedy")
class Greedy(Voter):
    @dataclass
    class Params:
        facing_weight: float = doc("a turn or pause scores for facing the target: metres per radian of "
                                   "bearing error", ge=0, default=0.5)

    def comment(self, s: Situation, actions) -> np.ndarray:
        tx, ty = s.target
        out = []
        for a, o in zip(actions, outcomes_for(s, actions)):
            score = -math.hypot(tx - o.x, ty - o.y)
            if a.kind != "forward" and s.expect != "authors":
                score -= self.params.facing_weight * abs(bearing(o.x, o.y, o.theta, s.target))
            out.append(score)
        return np.array(out, dtype=np.float64)
