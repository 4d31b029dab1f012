"""AvoidObstacles (tier 1): veto moves into obstructions the view shows.

A forward move is vetoed when the body could not complete it in this view (its predicted
outcome is blocked); a turn when the body would have less than 0.1 m ahead afterwards. A turn
toward what the laser cannot see (behind) is not vetoed on that account, and neither is any turn
while the body already has less than 0.1 m ahead: turning in place cannot collide, and a robot
wedged into a corner has no other way out.

A forward move that just collided without getting anywhere is vetoed too, with every longer one:
the laser sees hit points, not surfaces, so a body grazing a wall edge-on can be stopped where
the view showed room (the simulator stops a move 1 mm short of contact).
"""

from __future__ import annotations

from dataclasses import dataclass

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import free_toward, in_field, turn_angle


@register("AvoidObstacles")
class AvoidObstacles(Rule):
    @dataclass
    class Params:
        look_ahead_m: float = doc("a turn is vetoed when the body would have less than this ahead afterwards",
                                  ge=0, default=0.1)
        stuck_m: float = doc("a collided forward move that moved the robot less than this got nowhere", ge=0,
                             default=0.05)

    def _stuck(self, s: Situation) -> bool:
        """Whether the last move left the robot (about) where it was."""
        if len(s.recent) < 2:
            return True
        (x0, y0), (x1, y1) = s.recent[-2], s.recent[-1]
        return (x1 - x0) ** 2 + (y1 - y0) ** 2 < self.params.stuck_m ** 2

    def rule(self, s: Situation) -> Ruling:
        vetoes = {a for a, o in zip(s.actions, s.outcomes) if a.kind == "forward" and o.blocked}
        prev = s.previous
        if s.view.collided and prev is not None and prev.kind == "forward" and self._stuck(s):
            vetoes |= {a for a in s.actions if a.kind == "forward" and a.size >= prev.size}
        turns = [a for a in s.actions if a.kind in ("left", "right") and in_field(s, turn_angle(s, a))]
        if turns:
            room = free_toward(s, [0.0] + [turn_angle(s, a) for a in turns])
            if room[0] < self.params.look_ahead_m:
                turns, room = [], room[:1]
            room = room[1:]
            vetoes |= {a for a, r in zip(turns, room) if r < self.params.look_ahead_m}
        return Ruling(vetoes=frozenset(vetoes), reason=f"{len(vetoes)} moves into obstructions" if vetoes else "")
