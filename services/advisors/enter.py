"""Enter (tier 3): enter the skeleton region that holds the target.

When the target lies in a region the robot is not yet in, each action scores how close its
outcome comes to that region's centre (outcomes still outside count their shortfall twice), and
a turn or pause also scores for facing the centre. Otherwise no opinion (all 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Situation, Voter
from .registry import register
from ._regions import holding
from ._steer import bearing, outcomes_for


@register("Enter")
class Enter(Voter):
    @dataclass
    class Params:
        facing_weight: float = doc("a turn or pause scores for facing the region's centre: metres per radian of "
                                   "bearing error", ge=0, default=0.5)

    def comment(self, s: Situation, actions) -> np.ndarray:
        theirs = holding(s.regions, *s.target)
        p = s.pose
        if len(theirs) == 0 or theirs[0] in holding(s.regions, p.x, p.y):
            return np.zeros(len(actions))
        cx, cy, radius = np.asarray(s.regions, dtype=np.float64).reshape(-1, 3)[theirs[0]]
        out = []
        for a, o in zip(actions, outcomes_for(s, actions)):
            d = math.hypot(o.x - cx, o.y - cy)
            score = -d - max(0.0, d - radius)
            if a.kind != "forward" and s.expect != "authors":
                score -= self.params.facing_weight * abs(bearing(o.x, o.y, o.theta, (cx, cy)))
            out.append(score)
        return np.array(out, dtype=np.float64)
