"""LeastAngle (tier 3, linear and rotation forms): leave a region that does not hold the target
in the direction closest to the target (the authors' catalogue).

When the robot stands in a skeleton region (the one whose centre is nearest) and no region it
stands in holds the target, its ways out are that region's doors in the spatial model (or, when
`doors_first` is off or it has none, its exits). The way out chosen is the one whose direction
from the robot makes the least angle with the target's direction; each action then heads for it:

- Linear form: a forward move scores minus its outcome's distance from the way out.
- Rotation form: a turn scores minus the new heading's bearing error to it.

No opinion (all comments equal) without a model, outside every region, in a region that holds
the target, or in one with no way out learned.

Registered as `LeastAngle` and `LeastAngleRotation`, the authors' names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.geometry import wrap_angle
from shared.params import doc

from .registry import register
from ._forms import LINEAR, ROTATION, TwoForms, toward
from ._model import once_per_decision
from ._regions import holding


class _LeastAngle(TwoForms):
    @dataclass
    class Params:
        doors_first: bool = doc("leave through the region's doors (groups of exits) when it has any, else through "
                                "its exits", default=True)

    def way_out(self, s) -> tuple[float, float] | None:
        """The door or exit of the robot's region nearest the target's direction, or None (both
        forms ask it of the same decision: found once)."""
        return once_per_decision("least_angle", s, self.params, lambda: self._way_out(s))

    def _way_out(self, s) -> tuple[float, float] | None:
        if s.model is None or len(s.regions) == 0:
            return None
        p = s.pose
        mine = holding(s.regions, p.x, p.y)
        if len(mine) == 0 or set(mine.tolist()) & set(holding(s.regions, *s.target).tolist()):
            return None
        region = int(mine[0])
        ways = [(d.x, d.y) for d in s.model.doors_of(region)] if self.params.doors_first else []
        ways = ways or [(e.x, e.y) for e in s.model.exits_of(region)]
        if not ways:
            return None
        goal = math.atan2(s.target[1] - p.y, s.target[0] - p.x)
        return min(ways, key=lambda w: abs(wrap_angle(math.atan2(w[1] - p.y, w[0] - p.x) - goal)))

    def judge(self, s, actions):
        way = self.way_out(s)
        return None if way is None else toward(s, actions, self.form, way)


@register("LeastAngle")
class LeastAngle(_LeastAngle):
    form = LINEAR


@register("LeastAngleRotation")
class LeastAngleRotation(_LeastAngle):
    form = ROTATION
