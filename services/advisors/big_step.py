"""BigStep (tier 3): prefer the longest displacement.

A forward move scores the distance it covers, a turn 0, and pause a token -0.01: pause goes
nowhere and changes nothing, so when no forward move survives BigStep favours every turn over
waiting (without it, pause ties the turns on most voters and an unchanged view repeats it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Situation, Voter
from .registry import register
from ._steer import outcomes_for


@register("BigStep")
class BigStep(Voter):
    @dataclass
    class Params:
        pause_score: float = doc("what pause scores: below any turn (0) and any forward move, so that a turn is "
                                 "preferred to waiting", lt=0, default=-0.01)

    def comment(self, s: Situation, actions) -> np.ndarray:
        return np.array([self.params.pause_score if a.kind == "pause" else o.moved_m
                         for a, o in zip(actions, outcomes_for(s, actions))], dtype=np.float64)
