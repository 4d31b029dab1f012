"""RegionLeaver (tier 3): leave a skeleton region that does not hold the target (a dead end).

When the robot stands in regions none of which holds the target, each action scores the
distance of its outcome from the centre of the region it is most inside (nearest centre); a
turn or pause also scores for facing away from that centre. Otherwise no opinion (all 0).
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


@register("RegionLeaver")
class RegionLeaver(Voter):
    @dataclass
    class Params:
        facing_weight: float = doc("a turn or pause scores for facing away from the centre: metres per radian of "
                                   "bearing error", ge=0, default=0.5)

    def comment(self, s: Situation, actions) -> np.ndarray:
        p = s.pose
        mine = holding(s.regions, p.x, p.y)
        if len(mine) == 0 or len(np.intersect1d(mine, holding(s.regions, *s.target))):
            return np.zeros(len(actions))
        cx, cy, _ = np.asarray(s.regions, dtype=np.float64).reshape(-1, 3)[mine[0]]
        out = []
        for a, o in zip(actions, outcomes_for(s, actions)):
            d = math.hypot(o.x - cx, o.y - cy)
            score = d
            if a.kind != "forward" and s.expect != "authors" and d > 1e-6:  # face away from the centre: toward the point beyond us
                away = (2 * o.x - cx, 2 * o.y - cy)
                score -= self.params.facing_weight * abs(bearing(o.x, o.y, o.theta, away))
            out.append(score)
        return np.array(out, dtype=np.float64)
