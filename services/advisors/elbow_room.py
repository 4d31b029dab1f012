"""ElbowRoom (tier 3): keep away from obstructions: the distance from each action's outcome to
the nearest hit point of the view."""

from __future__ import annotations

import math

import numpy as np

from shared.perception import scan_points

from .base import Situation, Voter
from .registry import register
from ._steer import outcomes_for


@register("ElbowRoom")
class ElbowRoom(Voter):
    def comment(self, s: Situation, actions) -> np.ndarray:
        pts = scan_points(s.view)
        if len(pts) == 0:
            return np.zeros(len(actions))
        p = s.pose
        c, si = math.cos(p.theta), math.sin(p.theta)
        # turns and a pause end where the robot stands: each distinct end point is measured once
        where: dict[tuple[float, float], int] = {}
        which = [where.setdefault((q.x, q.y), len(where)) for q in outcomes_for(s, actions)]
        o = np.array(list(where), dtype=np.float64).reshape(-1, 2) - (p.x, p.y)
        local = np.stack([c * o[:, 0] + si * o[:, 1], -si * o[:, 0] + c * o[:, 1]], axis=1)  # in the robot frame
        nearest = np.hypot(pts[None, :, 0] - local[:, None, 0], pts[None, :, 1] - local[:, None, 1]).min(axis=1)
        return nearest[which]
