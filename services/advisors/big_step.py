"""BigStep (tier 3): prefer the longest displacement.

A forward move scores the distance it covers, a turn 0, and pause a token -0.01: pause goes
nowhere and changes nothing, so when no forward move survives BigStep favours every turn over
waiting (without it, pause ties the turns on most voters and an unchanged view repeats it).
"""

from __future__ import annotations

import numpy as np

from .base import Advisor, Situation, register
from ._steer import outcomes_for

PAUSE_SCORE = -0.01  # below any turn (0) and any forward move


@register("BigStep")
class BigStep(Advisor):
    tier = 3

    def comment(self, s: Situation, actions) -> np.ndarray:
        return np.array([PAUSE_SCORE if a.kind == "pause" else o.moved_m
                         for a, o in zip(actions, outcomes_for(s, actions))], dtype=np.float64)
