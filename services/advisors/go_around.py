"""GoAround (tier 3): when blocked ahead, turn toward the side with more room.

Blocked: the body has less than 0.5 m ahead. Each turn then scores the body's free distance in
its new heading (a heading outside the laser's arc scores 0); other actions score 0. When not
blocked the advisor has no opinion (all 0).

With `advisors.tier3_mode: authors` it votes as the authors' GoAroundRotation does, always: a
forward move or pause 0, a turn toward the side whose half of the scan has the longer mean range
(rotation index, from 1) / (the range straight ahead, at least 0.1 m), a turn the other way minus
that; after normalisation that is a steady lean toward the roomier side, strongest when blocked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Situation, Voter
from .registry import register
from ._steer import free_toward, in_field, turn_angle


@register("GoAround")
class GoAround(Voter):
    @dataclass
    class Params:
        blocked_m: float = doc("blocked: the body has less than this free distance ahead", gt=0,
                               default=0.5)

    def comment(self, s: Situation, actions) -> np.ndarray:
        if s.expect == "authors":
            return self.authors(s, actions)
        out = np.zeros(len(actions))
        if float(free_toward(s, [0.0])[0]) >= self.params.blocked_m:
            return out
        turns = [k for k, a in enumerate(actions) if a.kind in ("left", "right")
                 and in_field(s, turn_angle(s, a))]
        if turns:
            out[turns] = free_toward(s, [turn_angle(s, actions[k]) for k in turns])
        return out

    @staticmethod
    def authors(s: Situation, actions) -> np.ndarray:
        """Tier3GoAroundRotation::actionComment (a no-return beam reads as the laser's range)."""
        r = np.nan_to_num(s.view.ranges_array().astype(np.float64), nan=s.view.range_max,
                          posinf=s.view.range_max)
        out = np.zeros(len(actions))
        if len(r) < 2:
            return out
        half = len(r) // 2
        ahead = max(0.1, (r[half - 1] + r[half]) / 2.0)
        right, left = r[:half].sum() / half, r[half:-1].sum() / half  # as the authors' code sums and divides
        for k, a in enumerate(actions):
            if a.kind in ("left", "right"):
                toward_room = (a.kind == "left") == (left >= right) or left == right
                out[k] = (1 if toward_room else -1) * (a.size + 1) / ahead
        return out
