"""Convey (tier 3, linear and rotation forms): prefer cells that trails often cross, the
conveyors of the spatial model (the authors' catalogue).

- Linear form: a forward move scores `Conveyors.strength` (0: never crossed, 1: the busiest
  cell) at its predicted outcome.
- Rotation form: a turn scores the mean strength along its new heading, sampled every half
  cell over the body's free run in that direction up to `look_ahead_m` (one end point 1.6 m
  out would mostly fall in the robot's own 2 m cell and tell the turns apart poorly). A turn
  whose free run is shorter than half a cell scores the robot's own cell.

No opinion (all comments equal) without a model or conveyors, or when the judged actions all
land in equally crossed cells.

Registered as `ConveyLinear` and `ConveyRotation`, the authors' names.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .registry import register
from ._forms import LINEAR, ROTATION, TwoForms, ends, turn_runs


class _Convey(TwoForms):
    def judge(self, s, actions):
        conveyors = s.model.conveyors if s.model is not None else None
        if conveyors is None or not conveyors.counts.size or int(conveyors.counts.max()) <= 0:
            return None
        if self.form == LINEAR or s.expect == "authors":
            e = ends(s, actions, LINEAR, 0.0)
            return conveyors.strengths(e[:, 0], e[:, 1])
        p, step = s.pose, conveyors.cell_m / 2.0
        heading, run = turn_runs(s, actions, self.params.look_ahead_m)
        # samples every half cell along each heading; a turn's samples beyond its free run are left out
        along = step * np.arange(1, max(1, int(self.params.look_ahead_m / step + 1e-9)) + 1)
        use = along[None, :] <= run[:, None] + 1e-9
        got = conveyors.strengths(p.x + along[None, :] * np.cos(heading)[:, None],
                                  p.y + along[None, :] * np.sin(heading)[:, None])
        here = conveyors.strengths(p.x, p.y)
        n = use.sum(axis=1)
        return np.where(n > 0, (got * use).sum(axis=1) / np.maximum(n, 1), here)


@register("ConveyLinear")
class ConveyLinear(_Convey):
    form = LINEAR


@register("ConveyRotation")
class ConveyRotation(_Convey):
    form = ROTATION

    @dataclass
    class Params:
        look_ahead_m: float = doc("a turn is judged along the body's free run in its new heading, up to this far",
                                  gt=0, default=4.0)
