"""Unwedge (tier 1): a robot that has not moved for its last decisions backs out the way it came.

Wedged: the last `wedged_decisions` positions of this target all lie within `still_m` of the
current one. That happens when the body stands pressed against a wall in a pocket about as
wide as itself: every forward move is short of the 5 cm margin the outcome prediction keeps,
every turn but the smallest leaves less than AvoidObstacles' 0.1 m ahead, and the robot turns
back and forth by 5 degrees for the rest of its target (GCWorld list 3, seed 1, SemaFORR-A).

The way out is where the body just was: the newest recent position at least `out_m` away (the
body fitted there). Unwedge turns toward it (the rotation that best reduces the bearing error;
a turn in place cannot collide) and, facing it, moves forward by the longest move that fits
the free room by 1 cm and does not overshoot it. With no such position in memory (or no room
toward it) it moves ahead if a move fits, else turns toward the most room in view, else turns
90 degrees to look elsewhere. Having turned toward room, it moves into it at the next decision
even when that view shows none: under range noise a way barely wider than the body flickers
from one view to the next (GCWorld, `--noise realistic`: 908 turns a target in a 0.835 m gap,
never a move). The place itself is marked as
a tight spot in the sensed map (as FindAWay marks the spots it finds too tight), so that no
later way leads back into it. A forward move that collides in place touched something within 90
degrees of its heading, whatever the scan showed (the beams pass either side of a wall's end that
points at the robot: Hunter list 5, seed 0, 7,500 actions between two such headings); while the
robot stands there, moves go only along headings at least `contact_clear_rad` from each of those. It stands before
AvoidObstacles in tier 1: its moves are checked here with a 1 cm margin instead of 5 cm, and it
only speaks when every other rule has already left the robot standing still.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.geometry import wrap_angle
from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import bearing, free_toward, in_field, turn_angle

@register("Unwedge")
class Unwedge(Rule):
    @dataclass
    class Params:
        wedged_decisions: int = doc("wedged: the last this-many positions of this target ...", ge=1, default=10)
        still_m: float = doc("... all lie within this distance of the current one", ge=0, default=0.02)
        out_m: float = doc("the way out is the newest recent position at least this far away", gt=0,
                           default=0.45)
        fit_m: float = doc("its moves must fit the free room ahead by this margin (AvoidObstacles and the "
                           "outcome prediction keep more)", ge=0, default=0.01)
        tight_m: float = doc("the radius marked as too tight around where the robot got wedged (FindAWay's ways "
                             "then keep the body's centre 0.35 m from it, with the sensed map's 0.3 m clearance)",
                             gt=0, default=0.05)
        mark_away_m: float = doc("... marked once the robot is this far from it (not around the robot itself)", ge=0,
                                 default=0.38)
        commit_heading_rad: float = doc("after a turn toward room, the move into it is taken (whatever the next view "
                                        "shows) when the heading is within this of the one turned to (turn noise)",
                                        ge=0, le=math.pi, default=0.1)
        away_turn_rad: float = doc("after a move that collided in place, only turns at least this large are "
                                   "considered (not straight ahead again, nor a sliver off it)", ge=0,
                                   le=math.pi, default=math.radians(40))
        contact_clear_rad: float = doc("a forward move that collided in place touched something within 90 degrees "
                                       "of its heading: while the robot stands at that spot, it moves only along "
                                       "headings at least this far from every heading that collided there (a "
                                       "wall's thin end the laser's beams pass by stops the body where the scan "
                                       "shows room)", ge=0, le=math.pi, default=math.pi / 2)

    @classmethod
    def recent_needed(cls, params) -> int:
        return params.wedged_decisions

    def __init__(self, params=None):
        super().__init__(params)
        self.pending: tuple[float, float] | None = None  # where it got wedged, to mark once out
        self.facing_out: tuple[float, float] | None = None  # the way out the last move headed for
        self.no_way_out: set[tuple[float, float]] = set()  # ways out whose move collided in place
        self.turned_to: tuple[int, float, float] | None = None  # (step, heading, room) of a turn toward room
        self.collided_at: tuple[float, float] | None = None  # where forward moves collided in place
        self.collided_headings: list[float] = []  # ... and their headings (world frame)
        self.unroomy_at: tuple[float, float] | None = None  # where, facing some headings, the view showed no room
        self.unroomy: list[float] = []  # ... those headings (world frame)
        self.looked: list[float] | None = None  # [x, y, n]: n turns "to look elsewhere" made at (x, y)

    def wedged(self, s: Situation) -> bool:
        n = self.params.wedged_decisions
        if s.step_in_task < n or len(s.recent) < n:
            return False
        p = s.pose
        pts = np.asarray(s.recent[-n:], dtype=np.float64)
        return bool((np.hypot(pts[:, 0] - p.x, pts[:, 1] - p.y) <= self.params.still_m).all())

    def way_out(self, s: Situation) -> tuple[float, float] | None:
        p = s.pose
        for x, y in reversed(s.recent):
            if math.hypot(x - p.x, y - p.y) >= self.params.out_m:
                return x, y
        return None

    def _note_contact(self, s: Situation, bumped: bool) -> None:
        """Keep the headings whose forward moves collided in place at this spot; forget them once
        the robot stands elsewhere."""
        p, spot = s.pose, self.collided_at
        if spot is not None and math.hypot(p.x - spot[0], p.y - spot[1]) > self.params.still_m:
            self.collided_at, self.collided_headings = None, []
        spot = self.unroomy_at
        if spot is not None and math.hypot(p.x - spot[0], p.y - spot[1]) > self.params.still_m:
            self.unroomy_at, self.unroomy = None, []
        if bumped:
            self.collided_at = self.collided_at or (p.x, p.y)
            self.collided_headings.append(p.theta)

    def clear_of_contact(self, heading: float) -> bool:
        """Whether a move along this world heading keeps `contact_clear_rad` from every heading
        that collided in place here (the body touched something within 90 degrees of each)."""
        need = self.params.contact_clear_rad - 1e-9
        return all(abs(wrap_angle(heading - f)) >= need for f in self.collided_headings)

    def _forward(self, s: Situation, limit: float) -> Ruling | None:
        """The longest forward move that fits the room ahead by `fit_m` and stays within `limit`;
        none when a forward move from here just collided without getting anywhere (the laser
        sees hit points, not surfaces: a wall grazed edge-on stops the body where it showed room)."""
        prev = s.previous
        if s.view.collided and prev is not None and prev.kind == "forward":
            return None
        if not self.clear_of_contact(s.pose.theta):
            return None
        room = float(free_toward(s, [0.0])[0])
        sizes = [(s.body.forward_m[a.size], a) for a in s.actions if a.kind == "forward"]
        fits = [(m, a) for m, a in sizes if m + self.params.fit_m <= room and m <= limit + 1e-9]
        if not fits:
            return None
        length, action = max(fits, key=lambda ma: ma[0])
        return Ruling(mandate=action, reason=f"wedged: back out {length:g} m ({room:.2f} m of room)")

    def _committed(self, s: Situation, bumped: bool) -> Ruling | None:
        """Just turned toward room the last view showed: move into it, though this view shows
        none. A way barely wider than the body flickers from view to view under range noise (a
        few points of a jamb fall inside the body's width or not), and a robot that trusts only
        its latest view turns toward room, sees none, turns away, and never moves."""
        turned, self.turned_to = self.turned_to, None
        if turned is None or bumped or turned[0] != s.view.step - 1:
            return None
        if abs(wrap_angle(s.pose.theta - turned[1])) > self.params.commit_heading_rad or \
                not self.clear_of_contact(s.pose.theta):
            return None
        fits = [(s.body.forward_m[a.size], a) for a in s.actions if a.kind == "forward"
                and s.body.forward_m[a.size] + self.params.fit_m <= turned[2]]
        if not fits:
            return None
        length, action = max(fits, key=lambda ma: ma[0])
        return Ruling(mandate=action, reason=f"wedged: into the {turned[2]:.2f} m of room it turned toward "
                                             f"({length:g} m)")

    def rule(self, s: Situation) -> Ruling:
        p, pending = s.pose, self.pending
        if pending is not None and math.hypot(p.x - pending[0], p.y - pending[1]) > self.params.mark_away_m:
            # out of the place it got wedged in: mark it as a tight spot in the sensed map (once
            # the robot is clear of it, so that no way is closed around the robot itself), and
            # FindAWay's ways go around it instead of leading the robot back in
            if s.sensed is not None:
                s.sensed.block(self.pending[0], self.pending[1], self.params.tight_m, wedged=True)
            self.pending = None
        if not self.wedged(s):
            return Ruling()
        self.pending = (p.x, p.y)
        turns = [a for a in s.actions if a.kind in ("left", "right")]
        out = self.way_out(s)
        bumped = s.view.collided and s.previous is not None and s.previous.kind == "forward"
        self._note_contact(s, bumped)
        if bumped and out is not None and self.facing_out == out:
            self.no_way_out.add(out)  # the way it came collided: look for room elsewhere instead
        self.facing_out = None
        if out in self.no_way_out or (out is not None and not self.clear_of_contact(
                math.atan2(out[1] - s.pose.y, out[0] - s.pose.x))):
            out = None
        if out is not None and turns:
            p = s.pose
            b = bearing(p.x, p.y, p.theta, out)
            half = min(s.body.rotate_rad) / 2.0
            if abs(b) <= half and in_field(s, b):
                move = self._forward(s, math.hypot(out[0] - p.x, out[1] - p.y))
                if move is not None:
                    self.facing_out = out
                    return move
            else:
                turn = min(turns, key=lambda a: abs(wrap_angle(b - turn_angle(s, a))))
                return Ruling(mandate=turn, reason=f"wedged: turn {math.degrees(b):+.0f} deg toward where it came from")
        move = self._forward(s, math.inf)
        if move is not None:
            return move
        committed = self._committed(s, bumped)
        if committed is not None:
            return committed
        # facing this heading, the view shows no room for a move: a turn back to it is no way out,
        # whatever room a view from another heading showed there (the laser's field leaves out
        # what stands beside the body's path: Willow, list 5, seed 1, `sensed_keep_marks_after: 2`,
        # turned between two headings for 22 targets, each showing room at the other)
        self.unroomy_at = self.unroomy_at or (p.x, p.y)
        if all(abs(wrap_angle(p.theta - h)) > 1e-6 for h in self.unroomy):
            self.unroomy.append(p.theta)
        if not turns:
            return Ruling()
        seen = [a for a in turns if in_field(s, turn_angle(s, a))]
        if bumped:  # not straight ahead again, nor a sliver off it: that is where the body just stopped
            seen = [a for a in seen if abs(turn_angle(s, a)) >= self.params.away_turn_rad]
        clear = [a for a in seen if self.clear_of_contact(p.theta + turn_angle(s, a))]
        seen = clear or seen  # facing away from what it touched, where a turn can; else as before
        half = min(s.body.rotate_rad) / 2.0
        seen = [a for a in seen if all(abs(wrap_angle(p.theta + turn_angle(s, a) - h)) > half for h in self.unroomy)]
        if seen:  # the turn that faces the most room, if a move would fit there
            room = free_toward(s, [turn_angle(s, a) for a in seen])
            k = int(np.argmax(room))
            if room[k] >= min(s.body.forward_m) + self.params.fit_m:
                self.turned_to = (s.view.step, wrap_angle(p.theta + turn_angle(s, seen[k])), float(room[k]))
                return Ruling(mandate=seen[k], reason=f"wedged: turn toward {room[k]:.2f} m of room")
        return self._look_elsewhere(s, turns)

    def _look_elsewhere(self, s: Situation, turns) -> Ruling:
        """No room in view: turn left by the largest rotation; after each full circle of those
        at one spot, by the next smaller one once, so that the next circle faces new headings
        (Willow at `329a8cc`, SemaFORR-A: in a notch the one heading with room was barred by a
        move that collided there, and quarter turns cycled through the same four headings)."""
        p = s.pose
        if self.looked is None or math.hypot(p.x - self.looked[0], p.y - self.looked[1]) > self.params.still_m:
            self.looked = [p.x, p.y, 0]
        n = int(self.looked[2])
        self.looked[2] = n + 1
        lefts = sorted((a for a in turns if a.kind == "left"), key=lambda a: -turn_angle(s, a)) or turns
        circle = max(1, int(round(2 * math.pi / max(abs(turn_angle(s, lefts[0])), 1e-9))))
        k = 0
        if n % (circle + 1) == circle and len(lefts) > 1:
            k = 1 + (n // (circle + 1)) % (len(lefts) - 1)  # 45, then 15, then 5 degrees, and again
        return Ruling(mandate=lefts[k], reason="wedged, no room in view: turn to look elsewhere"
                                               + (" (to new headings)" if k else ""))
