"""Doorway (tier 1): before passing through a door, reposition to the roomier side (the
authors' catalogue).

A door ahead: a `Door` of a skeleton region the robot stands in (the spatial model's groups of
exits) whose centre lies within `within_m` and within `ahead_rad` of the heading. To pass it,
the body's straight run must reach `beyond_m` past the door's line (measured along the
heading). The rule compares the run from where the robot stands with the runs from `shift_m`
to its left and to its right (`free_distances_offsets`): the roomier side is the one with the
longer run. When the straight run does not pass but the roomier side's does, it mandates a
small turn toward that side: the smallest rotation up to `max_turn_rad` after which the run in
the new heading passes, else the smallest rotation that way; the forward moves that follow then
carry the body over.

Conservative, so that it cannot loop; it says nothing when:
- the straight run already passes (nothing to correct: this is how it ends once it has helped);
- neither side's run passes either (the door is blocked, or is no door: a small move cannot fix
  that, and the other advisors must);
- it has repositioned for this door `moves_per_door` times in this target already (counted when
  the turn is carried out), or the door is no longer ahead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.params import doc
from shared.perception import free_distances_offsets

from .base import Rule, Ruling, Situation
from .registry import register
from ._budget import Budget
from ._regions import holding
from ._steer import bearing, free_toward, in_field, turn_angle


@register("Doorway")
class Doorway(Rule):
    @dataclass
    class Params:
        within_m: float = doc("a door counts as ahead when its centre lies within this distance ...", gt=0,
                              default=2.5)
        ahead_rad: float = doc("... and within this angle of the heading", gt=0, le=math.pi / 2,
                               default=math.radians(30.0))
        beyond_m: float = doc("a straight run passes the door when it reaches this far past the door's line (a "
                              "learned door lies on its region's circle, where paths left it; the opening itself is "
                              "often a little farther)", ge=0, default=1.0)
        shift_m: float = doc("the sides compared: the body's straight run from this far to the left and to the "
                             "right", gt=0, default=0.2)
        max_turn_rad: float = doc("reposition by a turn of at most this size", gt=0, le=math.pi,
                                  default=math.radians(15.0))
        moves_per_door: int = doc("reposition for one door at most this many times per target", ge=1, default=3)

    def __init__(self, params=None):
        super().__init__(params)
        self.budget = Budget()

    def door_ahead(self, s: Situation):
        """(door, distance, bearing) of the nearest door ahead, or None."""
        if s.model is None or not s.model.doors or len(s.regions) == 0:
            return None
        p, best = s.pose, None
        for region in holding(s.regions, p.x, p.y):
            for d in s.model.doors_of(int(region)):
                dist, b = math.hypot(d.x - p.x, d.y - p.y), bearing(p.x, p.y, p.theta, (d.x, d.y))
                if dist <= self.params.within_m and abs(b) <= self.params.ahead_rad and (best is None or dist < best[1]):
                    best = (d, dist, b)
        return best

    def rule(self, s: Situation) -> Ruling:
        self.budget.update(s)
        found = self.door_ahead(s)
        if found is None:
            return Ruling()
        door, dist, b = found
        key = (round(door.x, 3), round(door.y, 3))
        if not self.budget.left(key, self.params.moves_per_door):
            return Ruling()
        shift, beyond = self.params.shift_m, self.params.beyond_m
        straight, left, right = free_distances_offsets(s.view, s.body.radius_m, np.array([0.0]),
                                                       [0.0, shift, -shift])[:, 0]
        need = dist * math.cos(b) + beyond
        if straight >= need or max(left, right) < need:
            return Ruling()
        kind = "left" if left >= right else "right"
        turns = sorted((a for a in s.actions if a.kind == kind and s.body.rotate_rad[a.size] <= self.params.max_turn_rad
                        + 1e-9 and in_field(s, turn_angle(s, a))), key=lambda a: s.body.rotate_rad[a.size])
        if not turns:
            return Ruling()
        runs = free_toward(s, [turn_angle(s, a) for a in turns])
        passing = [a for a, run in zip(turns, runs) if run >= dist * math.cos(b - turn_angle(s, a)) + beyond]
        action = passing[0] if passing else turns[0]
        self.budget.spend(key, action)
        return Ruling(mandate=action, reason=f"door {dist:.1f} m ahead: straight run {straight:.1f} m of {need:.1f}; "
                                             f"{max(left, right):.1f} m from {shift:g} m to the {kind}: turn "
                                             f"{math.degrees(abs(turn_angle(s, action))):.0f} deg {kind}")
