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
        out = []
        for o in outcomes_for(s, actions):
            dx, dy = o.x - p.x, o.y - p.y
            local = np.array([c * dx + si * dy, -si * dx + c * dy])  # the outcome in the robot frame
            out.append(float(np.hypot(*(pts - local).T).min()))
        return np.array(out, dtype=np.float64)
