"""Explorer (tier 3): move away from recently visited positions (-sum of 1 / max(d, 1))."""

from __future__ import annotations

import numpy as np

from .base import Situation, Voter
from .registry import register
from ._steer import outcomes_for


@register("Explorer")
class Explorer(Voter):
    def comment(self, s: Situation, actions) -> np.ndarray:
        if not s.recent:
            return np.zeros(len(actions))
        seen = np.asarray(s.recent, dtype=np.float64).reshape(-1, 2)
        ends = np.array([(o.x, o.y) for o in outcomes_for(s, actions)], dtype=np.float64).reshape(-1, 2)
        d = np.hypot(ends[:, None, 0] - seen[None, :, 0], ends[:, None, 1] - seen[None, :, 1])
        return -(1.0 / np.maximum(d, 1.0)).sum(axis=1)
