"""AvoidObstacles (tier 1): veto moves into obstructions the view shows.

A forward move is vetoed when the body could not complete it in this view (its predicted
outcome is blocked); a turn when the body would have less than 0.1 m ahead afterwards. A turn
toward what the laser cannot see (behind) is not vetoed on that account, and neither is any turn
while the body already has less than 0.1 m ahead: turning in place cannot collide, and a robot
wedged into a corner has no other way out.

A forward move that just collided without getting anywhere is vetoed too, with every longer one:
the laser sees hit points, not surfaces, so a body grazing a wall edge-on can be stopped where
the view showed room (the simulator stops a move 1 mm short of contact).

And the place remembers it (`contacts`): while the robot stands where a forward move collided
without getting anywhere, a forward move in any heading within 90 degrees of the contact is
vetoed too, whatever the view says. The contact is where the move's nearest scan point lies (a
body stopped against a wall touches it there); any heading less than 90 degrees from it pushes
the body into it again. Under range noise the moves are read with the body less a graze
(`shared.perception.graze_m`), so a wall the body touches reads 3 cm away: without the memory,
the robot tried again and again at nearly the heading that had just collided (GCWorld,
`--noise realistic`: 539 of 833 forward moves a run that collided in place came within 3 cm
and 30 decisions of another, at a median 0.03 rad from its heading; 769 of the 833 stopped
against a jamb's corner 71-86 degrees off the heading, a point the graze-narrowed body passes
beside). An exact view has no graze and its free runs see the contact, so it keeps no memory:
noise-free runs are as they were.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.geometry import wrap_angle
from shared.params import doc
from shared.perception import graze_m, scan_points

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
        contact_here_m: float = doc("a contact found by a collided forward move holds while the robot stands "
                                    "within this of where it was found", ge=0, default=0.02)
        contact_near_m: float = doc("the contact is the nearest scan point within this of the body's edge, ahead "
                                    "of its centre along the move (none nearer: the contact is straight ahead)",
                                    gt=0, default=0.1)
        contacts_kept: int = doc("how many contacts are remembered (the newest)", ge=0, default=8)

    def __init__(self, params=None):
        super().__init__(params)
        self.contacts: list[tuple[float, float, float]] = []  # (x, y, world direction) of each contact
        self.last: tuple[int, float] | None = None  # (step, heading) of the view decided last

    def _stuck(self, s: Situation) -> bool:
        """Whether the last move left the robot (about) where it was."""
        if len(s.recent) < 2:
            return True
        (x0, y0), (x1, y1) = s.recent[-2], s.recent[-1]
        return (x1 - x0) ** 2 + (y1 - y0) ** 2 < self.params.stuck_m ** 2

    def _contact(self, s: Situation, heading: float) -> float:
        """The world direction of what a forward move along `heading` just stopped against."""
        p = s.pose
        pts = scan_points(s.view)
        rel = wrap_angle(heading - p.theta)
        along = pts[:, 0] * math.cos(rel) + pts[:, 1] * math.sin(rel)
        d = np.hypot(pts[:, 0], pts[:, 1])
        near = (along > 0) & (d <= s.body.radius_m + self.params.contact_near_m)
        if not near.any():
            return heading
        k = int(np.flatnonzero(near)[np.argmin(d[near])])
        return wrap_angle(p.theta + math.atan2(pts[k, 1], pts[k, 0]))

    def _remember(self, s: Situation, stuck: bool) -> None:
        p, last = s.pose, self.last
        self.last = (s.view.step, p.theta)
        if (stuck and last is not None and last[0] == s.view.step - 1 and self.params.contacts_kept > 0
                and graze_m(s.view) > 0.0):
            self.contacts.append((p.x, p.y, self._contact(s, last[1])))
            del self.contacts[:-self.params.contacts_kept]

    def _against_contact(self, s: Situation) -> bool:
        """Whether the heading pushes the body into a contact found where it stands."""
        p, here = s.pose, self.params.contact_here_m
        return any(math.hypot(x - p.x, y - p.y) <= here and abs(wrap_angle(p.theta - d)) < math.pi / 2
                   for x, y, d in self.contacts)

    def rule(self, s: Situation) -> Ruling:
        vetoes = {a for a, o in zip(s.actions, s.outcomes) if a.kind == "forward" and o.blocked}
        prev = s.previous
        stuck = s.view.collided and prev is not None and prev.kind == "forward" and self._stuck(s)
        if stuck:
            vetoes |= {a for a in s.actions if a.kind == "forward" and a.size >= prev.size}
        self._remember(s, stuck)
        if self.contacts and graze_m(s.view) > 0.0 and self._against_contact(s):
            vetoes |= {a for a in s.actions if a.kind == "forward"}
        turns = [a for a in s.actions if a.kind in ("left", "right") and in_field(s, turn_angle(s, a))]
        if turns:
            room = free_toward(s, [0.0] + [turn_angle(s, a) for a in turns])
            if room[0] < self.params.look_ahead_m:
                turns, room = [], room[:1]
            room = room[1:]
            vetoes |= {a for a, r in zip(turns, room) if r < self.params.look_ahead_m}
        return Ruling(vetoes=frozenset(vetoes), reason=f"{len(vetoes)} moves into obstructions" if vetoes else "")
