"""AvoidObstacles (tier 1): veto moves into obstructions the view shows.

A forward move is vetoed when the body could not complete it in this view (its predicted
outcome is blocked); a turn when the body would have less than 0.1 m ahead afterwards. A turn
toward what the laser cannot see (behind) is not vetoed on that account, and neither is any turn
while the body already has less than 0.1 m ahead: turning in place cannot collide, and a robot
wedged into a corner has no other way out.

A forward move that just collided without getting anywhere is vetoed too, with every longer one:
the laser sees hit points, not surfaces, so a body grazing a wall edge-on can be stopped where
the view showed room (the simulator stops a move 1 mm short of contact).

With `rule: laser` (the authors' code, AgentState::maxForwardAction and
Tier1Advisor::advisorAvoidObstacles; on in the paper profile) the view's ranges decide, not the
body's swept run: a forward move is vetoed unless it is shorter than the nearest hit within
`sweep_rad` either side of the heading less `sweep_margin_m` (their maxForwardActionSweepAngle
0.5236 rad and maxForwardActionBuffer 0.1 m), and a turn is vetoed when the laser reaches less
than `look_ahead_m` in the direction it would face (the nearest of the five beams there). So a
step is as long as the cone ahead is clear, which keeps the robot to short steps near walls and
in doorways, where the body's own run would allow a long one; and a body that fits a narrow
gap can still turn in it. The body's own run still vetoes a forward move it could not complete.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import free_toward, in_field, turn_angle


_CONES: dict[tuple, np.ndarray] = {}  # (angle_min, angle_increment, beams, sweep) -> the beams within the cone


def _cone(v, sweep_rad: float) -> np.ndarray:
    """Which beams lie within `sweep_rad` of the heading (a laser keeps its beams: computed once)."""
    key = (v.angle_min, v.angle_increment, v.beams, sweep_rad)
    if key not in _CONES:
        _CONES.clear()
        _CONES[key] = np.abs(v.angles()) <= sweep_rad
    return _CONES[key]


@register("AvoidObstacles")
class AvoidObstacles(Rule):
    @dataclass
    class Params:
        look_ahead_m: float = doc("a turn is vetoed when the body would have less than this ahead afterwards",
                                  ge=0, default=0.1)
        stuck_m: float = doc("a collided forward move that moved the robot less than this got nowhere", ge=0,
                             default=0.05)
        rule: str = doc("what a move must clear: 'body' (ours: the body's swept run ahead, and after a turn) or "
                        "'laser' (the authors' code: the nearest hit in a cone ahead, and the laser's reach where "
                        "a turn would face)", choices=("body", "laser"), default="body")
        sweep_rad: float = doc("'laser': the cone either side of the heading a forward move must clear (authors' "
                               "maxForwardActionSweepAngle)", gt=0, le=math.pi, default=0.5236)
        sweep_margin_m: float = doc("'laser': ... by this much more than the move (authors' maxForwardActionBuffer)",
                                    ge=0, default=0.1)

    def _stuck(self, s: Situation) -> bool:
        """Whether the last move left the robot (about) where it was."""
        if len(s.recent) < 2:
            return True
        (x0, y0), (x1, y1) = s.recent[-2], s.recent[-1]
        return (x1 - x0) ** 2 + (y1 - y0) ** 2 < self.params.stuck_m ** 2

    def _laser(self, s: Situation) -> set:
        """The authors' vetoes: forward moves not shorter than the cone's nearest hit less the
        margin; turns toward less than the look-ahead of laser."""
        v, p = s.view, self.params
        r = v.ranges_array()
        cone = r[_cone(v, p.sweep_rad)]
        clear = (float(cone.min()) if cone.size else float(v.range_max)) - p.sweep_margin_m
        vetoes = {a for a in s.actions if a.kind == "forward" and s.body.forward_m[a.size] >= clear}
        last = len(r) - 1
        for a in s.actions:
            if a.kind in ("left", "right") and in_field(s, turn_angle(s, a)):
                k = min(max(int(round((turn_angle(s, a) - v.angle_min) / v.angle_increment)), 0), last)
                if float(r[max(0, k - 2):k + 3].min()) < p.look_ahead_m:
                    vetoes.add(a)
        return vetoes

    def rule(self, s: Situation) -> Ruling:
        vetoes = {a for a, o in zip(s.actions, s.outcomes) if a.kind == "forward" and o.blocked}
        prev = s.previous
        if s.view.collided and prev is not None and prev.kind == "forward" and self._stuck(s):
            vetoes |= {a for a in s.actions if a.kind == "forward" and a.size >= prev.size}
        if self.params.rule == "laser":
            vetoes |= self._laser(s)
            return Ruling(vetoes=frozenset(vetoes), reason=f"{len(vetoes)} moves into obstructions" if vetoes else "")
        turns = [a for a in s.actions if a.kind in ("left", "right") and in_field(s, turn_angle(s, a))]
        if turns:
            room = free_toward(s, [0.0] + [turn_angle(s, a) for a in turns])
            if room[0] < self.params.look_ahead_m:
                turns, room = [], room[:1]
            room = room[1:]
            vetoes |= {a for a, r in zip(turns, room) if r < self.params.look_ahead_m}
        return Ruling(vetoes=frozenset(vetoes), reason=f"{len(vetoes)} moves into obstructions" if vetoes else "")
