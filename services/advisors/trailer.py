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


_LAST: list = []  # [view, model, the rest it was asked about, the marker]: the decision asked last


class _Trailer(TwoForms):
    @dataclass
    class Params:
        within_m: float = doc("markers farther than this are not looked for", gt=0, default=20.0)
        min_distance_m: float = doc("a marker closer than this is underfoot, not one to head for", ge=0,
                                    default=0.75)
        reach_slack_m: float = doc("a marker is visible when the body's free run toward it gets this close to it",
                                   ge=0, default=0.3)

    def marker(self, s) -> tuple[float, float] | None:
        """The marker to head for, or None (both forms ask it of the same decision: kept once)."""
        if s.model is None or not s.model.trails:
            return None
        key = (s.target, s.model.version, len(s.model.trails), s.body.radius_m, self.params)
        if _LAST and _LAST[0] is s.view and _LAST[1] is s.model and _LAST[2] == key:
            return _LAST[3]
        found = self._marker(s)
        _LAST[:] = [s.view, s.model, key, found]
        return found

    def _marker(self, s) -> tuple[float, float] | None:
        pts, trail, index = markers(s.model)
        p, (tx, ty), prm = s.pose, s.target, self.params
        dist = np.hypot(pts[:, 0] - p.x, pts[:, 1] - p.y)
        near = np.flatnonzero((dist >= prm.min_distance_m) & (dist <= prm.within_m))
        if not len(near):
            return None
        # each trail's markers in sight of the laser, farthest along first (toward the target's end)
        beam, _, _ = visible_points(s, pts[near], prm.reach_slack_m, beams_only=True)
        queue = {}
        for k in near[beam]:
            queue.setdefault(int(trail[k]), []).append(int(k))
        for t, ks in queue.items():
            ms = s.model.trails[t].markers
            ahead = math.hypot(ms[-1][0] - tx, ms[-1][1] - ty) <= math.hypot(ms[0][0] - tx, ms[0][1] - ty)
            ks.sort(key=lambda k: index[k], reverse=ahead)
        # the body's clearance, asked of one candidate per trail at a time: the first usually passes,
        # so this is one query, rarely two or three
        chosen = {}
        while queue:
            heads = [(t, ks.pop(0)) for t, ks in queue.items()]
            seen, _, _ = visible_points(s, pts[[k for _, k in heads]], prm.reach_slack_m)
            for (t, k), ok in zip(heads, seen):
                if ok:
                    chosen[t] = k
                if ok or not queue[t]:
                    del queue[t]
        best, best_gap = None, math.hypot(tx - p.x, ty - p.y)  # it must lead nearer the target than here
        for t, k in sorted(chosen.items()):
            gap = math.hypot(pts[k, 0] - tx, pts[k, 1] - ty)
            if gap < best_gap:
                best, best_gap = (float(pts[k, 0]), float(pts[k, 1])), gap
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
