"""UnlikelyField (tier 3, linear and rotation forms): the general direction of the target,
avoiding dead-end regions (the authors' catalogue).

A field over the plane: each end point (see `_forms`) scores minus its distance to the target,
less a penalty for lying in a dead end: for every skeleton region the spatial model calls a
dead end (`SpatialModel.dead_end`: left only toward one place) and that does not hold the
target, the depth of the point inside the region's circle grown by `margin_m`, times
`avoid_weight`. A robot inside a dead end is pushed out of it, one outside steers round it.

No opinion (all comments equal) when there is no model, or no dead end reaches any end point
or the robot itself: the field is then Greedy's, and Greedy already says it.

Registered as `UnlikelyField` (linear: forward moves) and `UnlikelyFieldRotation` (turns), the
authors' names.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .registry import register
from ._forms import LINEAR, ROTATION, TwoForms, ends
from ._model import dead_ends, once_per_decision
from ._regions import holding


def _dead_regions(s) -> np.ndarray:
    """(n, 3) the skeleton regions the model calls dead ends that do not hold the target."""
    regions = np.asarray(s.regions, dtype=np.float64).reshape(-1, 3)
    theirs = set(holding(regions, *s.target).tolist())
    return regions[sorted(i for i in dead_ends(s.model) - theirs if 0 <= i < len(regions))]


class _UnlikelyField(TwoForms):
    @dataclass
    class Params:
        margin_m: float = doc("a dead end repels from this far outside its circle", ge=0, default=1.0)
        avoid_weight: float = doc("metres of target distance a metre of depth in a dead end costs", ge=0,
                                  default=2.0)

    def judge(self, s, actions):
        if s.model is None or len(s.regions) == 0:
            return None
        r = once_per_decision("unlikely_field", s, None, lambda: _dead_regions(s))
        if not len(r):
            return None
        e = ends(s, actions, self.form, self.params.look_ahead_m if self.form == ROTATION else 0.0)
        pts = np.vstack([e, [[s.pose.x, s.pose.y]]])
        depth = r[:, 2][None, :] + self.params.margin_m - np.hypot(pts[:, None, 0] - r[None, :, 0],
                                                                  pts[:, None, 1] - r[None, :, 1])
        penalty = np.clip(depth, 0.0, None).sum(axis=1)
        if not penalty.any():
            return None
        tx, ty = s.target
        return -np.hypot(e[:, 0] - tx, e[:, 1] - ty) - self.params.avoid_weight * penalty[:-1]


@register("UnlikelyField")
class UnlikelyField(_UnlikelyField):
    form = LINEAR


@register("UnlikelyFieldRotation")
class UnlikelyFieldRotation(_UnlikelyField):
    form = ROTATION

    @dataclass
    class Params(_UnlikelyField.Params):
        look_ahead_m: float = doc("a turn is judged at the body's free run along its new heading, up to this far "
                                  "(authors' code: 1.6 m)", gt=0, default=1.6)
