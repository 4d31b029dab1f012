"""Trailer (tier 3, linear and rotation forms): head for the farthest visible marker of a
learned trail (the authors' catalogue).

A trail is one earlier target's path, cleaned to markers that each see the next. A marker is
visible when it lies in the laser's arc and the body's free run toward it in the current view
reaches it (less `reach_slack_m`). Each trail is followed toward whichever of its ends lies
nearer the current target; the marker the advisor heads for is the farthest visible one along
its trail, of the trail whose such marker lies nearest the target, and only when that marker is
nearer the target than the robot is (a trail that leads away is no help).

- Linear form: a forward move scores minus its outcome's distance from the marker.
- Rotation form: a turn scores minus the new heading's bearing error to the marker.

No opinion (all comments equal) without a model, without trails, or with no useful marker in
sight.

Registered as `TrailerLinear` and `TrailerRotation`, the authors' names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .registry import register
from ._forms import LINEAR, ROTATION, TwoForms, toward
from ._model import markers
from ._steer import visible_points


class _Trailer(TwoForms):
    @dataclass
    class Params:
        within_m: float = doc("markers farther than this are not looked for", gt=0, default=20.0)
        min_distance_m: float = doc("a marker closer than this is underfoot, not one to head for", ge=0,
                                    default=0.75)
        reach_slack_m: float = doc("a marker is visible when the body's free run toward it gets this close to it",
                                   ge=0, default=0.3)

    def marker(self, s) -> tuple[float, float] | None:
        """The marker to head for, or None."""
        if s.model is None or not s.model.trails:
            return None
        pts, trail, index = markers(s.model)
        p, tx, ty = s.pose, *s.target
        near = np.flatnonzero((np.abs(pts[:, 0] - p.x) <= self.params.within_m)
                              & (np.abs(pts[:, 1] - p.y) <= self.params.within_m))
        if not len(near):
            return None
        seen, _, dist = visible_points(s, pts[near], self.params.reach_slack_m)
        ok = seen & (dist >= self.params.min_distance_m) & (dist <= self.params.within_m)
        best, best_gap = None, math.hypot(tx - p.x, ty - p.y)  # it must lead nearer the target than here
        for t in np.unique(trail[near[ok]]):
            ms = s.model.trails[t].markers
            ahead = 1 if math.hypot(ms[-1][0] - tx, ms[-1][1] - ty) <= math.hypot(ms[0][0] - tx, ms[0][1] - ty) else -1
            mine = near[ok][trail[near[ok]] == t]
            x, y = pts[mine[np.argmax(ahead * index[mine])]]
            gap = math.hypot(x - tx, y - ty)
            if gap < best_gap:
                best, best_gap = (float(x), float(y)), gap
        return best

    def judge(self, s, actions):
        goal = self.marker(s)
        return None if goal is None else toward(s, actions, self.form, goal)


@register("TrailerLinear")
class TrailerLinear(_Trailer):
    form = LINEAR


@register("TrailerRotation")
class TrailerRotation(_Trailer):
    form = ROTATION
