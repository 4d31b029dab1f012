"""Greedy (tier 3): get closer to the target; a turn or pause also scores for facing it."""

from __future__ import annotations

import math

import numpy as np

from .base import Advisor, Situation, register
from ._steer import bearing, outcomes_for

FACING_WEIGHT = 0.5  # metres per radian of bearing error, for actions that do not move


@register("Greedy")
class Greedy(Advisor):
    tier = 3

    def comment(self, s: Situation, actions) -> np.ndarray:
        tx, ty = s.target
        out = []
        for a, o in zip(actions, outcomes_for(s, actions)):
            score = -math.hypot(tx - o.x, ty - o.y)
            if a.kind != "forward":
                score -= FACING_WEIGHT * abs(bearing(o.x, o.y, o.theta, s.target))
            out.append(score)
        return np.array(out, dtype=np.float64)
