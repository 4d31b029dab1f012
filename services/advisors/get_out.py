"""GetOut (tier 1): a robot confined to 1 m for its last decisions heads for open space.

Confined: the last `confined_decisions` positions all lie within 1 m of their mean. The
advisor then mandates a turn toward the most open direction in view (largest free distance for
the body); when that direction is straight ahead it mandates the longest unblocked forward move
instead (so it does not turn forever in place), and when nothing in view is open it turns 90
degrees to look elsewhere.

With `escape_m` > 0 (the authors' GetOut, read from their code: commit to a way out), a
confined robot instead picks the most open direction of its scan, sets a point up to `escape_m`
along it as its way out and keeps heading there, decision after decision, whether or not it is
still confined, until it stands within `escape_reached_m` of the point, no forward move toward it
is unblocked, `escape_decisions` decisions have passed, or a new target begins. Off by default.

With `retrace` (the authors' `Tier1Advisor::advisorGetOut`, read from their code; on in the paper
profile), a confined robot turns right by the largest rotation, binding, and once its last four
actions were such turns (whichever rule chose them) it looks back along its own trail: the
positions it passed, 0.1 m apart with their loops erased, kept by GetOut from every request's
recent positions, so a robot that has wandered round one spot for hundreds of decisions still
has the way it came. The way
back runs to the first of them, more than `confined_m` away, that none of the last four views
sees (and `retrace_beyond` more). It then heads, decision after decision, for the farthest
point of that way in sight; with none in sight, for the nearest of eight points half a metre
round it toward the way's end; else it turns left a quarter. It stops at the way's end, after
`retrace_decisions`, or when a new target begins. Its decisions stand against the vetoes (the
authors' controller takes GetOut's decision unchecked) where the body can make them: a turn in
place, or a forward move the body's own prediction clears when the laser rule struck them all.

With `turns_override_vetoes` (the authors' code; off in both profiles, see below), a turn GetOut
mandates stands even when an earlier rule vetoed it: their `Controller::tierOneDecision` takes
`advisorGetOut`'s turn without consulting the vetoes, where Victory, Enforcer and BehindYou
consult them. A turn is in place and cannot collide. Without it, a robot that drove into a slit
barely wider than its body (every turn leaves less than AvoidObstacles' 0.1 m ahead, and
NotOpposite forbids undoing the last one) can never turn round: SemaFORR-A on GCWorld list 2,
seed 4, 0.2 m body, spent all 40 targets in such a slit. Its turns then keep the direction of
the last turn (the authors' GetOut always turns right), or a confined robot with room on both
sides swings 90 degrees left and right for ever (SemaFORR-A, list 2, seed 0: 3,725 decisions).
Without `retrace` it turned a quarter at a time for whole tasks (GCWorld list 1, seed 0, both
navigators), so it is off; with `retrace` the quarter turns are binding in any case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import (beams_reach, bearing, forward_toward, free_toward, head_for, in_field, outcome_of, turn_angle,
                     turn_short_of, visible_points)


TRAIL_SPACING_M = 0.1  # the retrace's trail keeps positions at least this far apart
LONGEST_TASK = 1500  # confined_every: the requests carry enough positions for a task this many decisions long
RECENT_FOR_TRAIL = 100  # and merges each request's last this-many positions: decisions another rule took between


@register("GetOut")
class GetOut(Rule):
    @dataclass
    class Params:
        confined_decisions: int = doc("confined when the last this-many positions stay within confined_m of their "
                                      "mean (0 = never)", ge=0, default=10)
        confined_every: int = doc("... and one decision more for every this-many the task has taken (the authors' "
                                  "10 + positions / 50; 0 = a fixed count)", ge=0, default=0)
        confined_m: float = doc("... within this distance", ge=0, default=1.0)
        open_m: float = doc("a direction with less free distance than this is not a way out", ge=0, default=0.5)
        escape_m: float = doc("the authors' committed escape: head for a point this far along the scan's most "
                              "open direction until there (0 = off: one mandate per confined decision)", ge=0,
                              default=0.0)
        escape_reached_m: float = doc("... the way-out point counts as reached this close", gt=0, default=1.0)
        escape_decisions: int = doc("... and is given up after this many decisions", ge=1, default=30)
        escape_directions: int = doc("... the scan's directions it is chosen among", ge=2, default=45)
        retrace: bool = doc("the authors' GetOut (Tier1Advisor::advisorGetOut): confined, it turns right by the "
                            "largest rotation, binding, and after four such turns in a row retraces the robot's "
                            "trail back to the first of its positions the last four views do not see; it then "
                            "heads for the farthest point of that stretch in sight, decision after decision, until "
                            "it stands at its end, retrace_decisions have passed or a new target begins; off: "
                            "ours (turn toward room)", default=False)
        retrace_positions: int = doc("... the trail it keeps and looks back over (positions 0.1 m apart)", ge=1,
                                     default=400)
        retrace_beyond: int = doc("... and how many positions past the first unseen one it goes on (the authors' "
                                  "inserted waypoints run two further)", ge=0, default=2)
        retrace_decisions: int = doc("... and gives it up after this many decisions", ge=1, default=30)
        retrace_reached_m: float = doc("... the stretch's end counts as reached this close", gt=0, default=0.3)
        retrace_yields: bool = doc("... and after a retrace that ended within confined_m of where it began, it "
                                   "calls the robot confined again only once a whole confinement window has passed, "
                                   "so the other rules and the vote get those decisions (ours: the authors' retrace "
                                   "begins again at once, and a robot it cannot move turns in place for the rest of "
                                   "its task)", default=True)
        turns_override_vetoes: bool = doc("a turn it mandates stands against the earlier rules' vetoes (authors' "
                                          "code: Controller::tierOneDecision takes advisorGetOut's turn unchecked; "
                                          "a turn is in place and cannot collide)", default=False)

    def __init__(self, params=None):
        super().__init__(params)
        self.escape: tuple[float, float] | None = None  # the way-out point committed to
        self.escape_left = 0  # decisions it may still take
        self.last_step_in_task = -1
        self.route: list[tuple[float, float]] = []  # retrace: the trail back, in the order to travel it
        self.quarters = 0  # retrace: the robot's right quarter turns in a row, up to view step `known_step`
        self.known_step = -2
        self.views: list = []  # retrace: the views of the last four decisions it was asked about
        self.target: tuple[float, float] | None = None  # retrace: the target it last ruled for
        self.trail = np.zeros((0, 2))  # retrace: the robot's way here (x, y rows), loops erased
        self.trail_step = -1  # ... merged up to this view's step
        self.retrace_from: tuple[float, float] | None = None  # retrace: where the one under way began
        self.quiet_until = -1  # retrace: it calls the robot confined again from this step in the task on

    @classmethod
    def recent_needed(cls, params) -> int:
        most = params.confined_decisions + (LONGEST_TASK // params.confined_every if params.confined_every else 0)
        return max(most, RECENT_FOR_TRAIL if params.retrace else 0)

    def window(self, s: Situation) -> int:
        """How many of the last positions must stay close for the robot to count as confined."""
        n = self.params.confined_decisions
        if self.params.confined_every:
            n += s.step_in_task // self.params.confined_every
        return n

    def confined(self, s: Situation) -> bool:
        n = self.window(s)
        if n <= 0 or len(s.recent) < n:
            return False
        pts = np.asarray(s.recent[-n:], dtype=np.float64)
        return bool((np.hypot(*(pts - pts.mean(axis=0)).T) <= self.params.confined_m).all())

    def _committed(self, s: Situation) -> Ruling | None:
        """Head on for the way-out point, or drop it (None)."""
        if self.escape is None:
            return None
        p = s.pose
        dist = math.hypot(self.escape[0] - p.x, self.escape[1] - p.y)
        self.escape_left -= 1
        if dist <= self.params.escape_reached_m or self.escape_left < 0:
            self.escape = None
            return None
        action, why = head_for(s, bearing(p.x, p.y, p.theta, self.escape), dist)
        if action is None:
            self.escape = None
            return None
        return Ruling(mandate=action, reason=f"getting out toward ({self.escape[0]:.1f}, {self.escape[1]:.1f}): {why}")

    def _escape(self, s: Situation) -> Ruling | None:
        """Confined: commit to a point along the scan's most open direction (None: nothing open)."""
        v = s.view
        dirs = np.linspace(v.angle_min, v.angle_max, self.params.escape_directions)
        room = free_toward(s, dirs)
        k = int(np.argmax(room))
        if room[k] < self.params.open_m:
            return None
        p = s.pose
        reach = min(float(room[k]), self.params.escape_m)
        self.escape = (p.x + reach * math.cos(p.theta + dirs[k]), p.y + reach * math.sin(p.theta + dirs[k]))
        self.escape_left = self.params.escape_decisions
        return self._committed(s)

    def _retrace_from_here(self, s: Situation) -> list[tuple[float, float]]:
        """The trail back from the newest position the last four views see to the first one none
        of them sees (and `retrace_beyond` more), in the order to travel it; [] when none is left."""
        trail = self.trail[:-1]  # the current position left out
        if not len(trail):
            return []
        seen = np.zeros(len(trail), dtype=bool)
        for v in self.views:
            seen |= beams_reach(v, trail)[0]
        # out of the spot it is confined to: a knot of positions round the robot, some hidden by
        # the jamb it stands at, is no way back
        p = s.pose
        away = np.hypot(trail[:, 0] - p.x, trail[:, 1] - p.y) > self.params.confined_m
        if not away.any():
            return []
        unseen = np.flatnonzero(~seen & away)
        first_unseen = int(unseen[-1]) if len(unseen) else int(np.flatnonzero(away)[0])  # walking back from the newest
        end = max(0, first_unseen - self.params.retrace_beyond)
        return [tuple(map(float, q)) for q in trail[end:][::-1]]

    def _retracing(self, s: Situation) -> Ruling | None:
        """Head on along the route back, or drop it (None: at its end, out of decisions)."""
        if not self.route:
            return None
        p = s.pose
        self.escape_left -= 1
        end = self.route[-1]
        if math.hypot(end[0] - p.x, end[1] - p.y) <= self.params.retrace_reached_m or self.escape_left < 0:
            self.route = []
            if self.params.retrace_yields and self.retrace_from is not None and \
                    math.hypot(self.retrace_from[0] - p.x, self.retrace_from[1] - p.y) <= self.params.confined_m:
                self.quiet_until = s.step_in_task + self.window(s)  # it got nowhere: let the others try
            return None
        while math.hypot(self.route[0][0] - p.x, self.route[0][1] - p.y) <= self.params.retrace_reached_m:
            del self.route[0]  # passed (the stretch's end is not: it is farther than that)
        why = f"retracing the trail to ({end[0]:.1f}, {end[1]:.1f})"
        seen, b, dist = self._in_front(s, self.route)
        if seen.any():
            k = int(np.flatnonzero(seen)[-1])  # the farthest along the way back in sight
            going = self._toward(s, float(b[k]), float(dist[k]), why)
            if going is not None:
                del self.route[:k]
                return going
        # the way back out of sight: the authors step half a metre, toward its end, where the view
        # lets, else turn left a quarter to look elsewhere
        steps = [(p.x + dx, p.y + dy) for dx, dy in ((0.5, 0), (-0.5, 0), (0, 0.5), (0, -0.5),
                                                      (0.5, 0.5), (-0.5, -0.5), (-0.5, 0.5), (0.5, -0.5))]
        seen, b, dist = self._in_front(s, steps)
        order = sorted(range(len(steps)), key=lambda i: math.hypot(steps[i][0] - end[0], steps[i][1] - end[1]))
        for i in order:
            going = self._toward(s, float(b[i]), float(dist[i]), "retracing: half a metre toward the trail's end") \
                if seen[i] else None
            if going is not None:
                return going
        return self._quarter(s, "left", "retracing: the trail out of sight, turn left a quarter")

    @staticmethod
    def _in_front(s: Situation, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`visible_points`, within 90 degrees of the heading: near the laser's edge the body's
        sweep has no beams beside it, so a point there looks clear and, turned to, is not (the
        0.8 m body on GCWorld turned toward one and back for hundreds of decisions)."""
        seen, b, dist = visible_points(s, points, 0.0)
        return seen & (np.abs(b) <= math.pi / 2 + 1e-9), b, dist

    def _toward(self, s: Situation, b: float, dist: float, why: str) -> Ruling | None:
        """Head for a point of the way back as the rules before leave it; else, as the authors'
        controller takes GetOut's decision unchecked, by the body's own prediction: a turn in place,
        or the longest forward move the body can make toward it (the laser rule's 30-degree sweep
        strikes every move where the robot came in past a jamb; its trail shows the way is there)."""
        action, how = head_for(s, b, dist)
        if action is not None:
            return Ruling(mandate=action, reason=f"{why}: {how}", binding=action.kind in ("left", "right"))
        if abs(b) <= min(s.body.rotate_rad) + 1e-9:
            action, how = forward_toward(s, dist)
            return None if action is None else Ruling(mandate=action, reason=f"{why}: {how}", binding=True)
        turn = turn_short_of(s, b)  # a turn is in place: the largest short of the bearing, vetoed or not
        if turn is None:
            return None
        return Ruling(mandate=turn, reason=f"{why}: turn {math.degrees(b):+.0f} deg off", binding=True)

    @staticmethod
    def _largest(s: Situation, kind: str):
        turns = [a for a in s.actions if a.kind == kind]
        return max(turns, key=lambda a: s.body.rotate_rad[a.size]) if turns else None

    def _quarter(self, s: Situation, kind: str, why: str) -> Ruling:
        turn = self._largest(s, kind)
        return Ruling() if turn is None else Ruling(mandate=turn, reason=why, binding=True)

    def _remember(self, s: Situation) -> None:
        """Keep the robot's trail as distinct positions (`TRAIL_SPACING_M` apart), over every
        request's recent positions since the last: a robot that turned in place for hundreds of
        decisions still has the way it came (the request carries only its last positions)."""
        step = s.view.step
        if self.trail_step < 0 or step < self.trail_step:  # the first request, or a restarted run
            self.trail, new = np.zeros((0, 2)), s.recent
        else:
            new = s.recent[len(s.recent) - min(len(s.recent), step - self.trail_step):]
        self.trail_step = step
        for x, y in [*new, (s.pose.x, s.pose.y)]:
            self._pass(float(x), float(y))
        self.trail = self.trail[-self.params.retrace_positions:]

    def _pass(self, x: float, y: float) -> None:
        """Add a position to the trail with its loops erased: back within `TRAIL_SPACING_M` of an
        earlier position, the trail is cut back to that one, so a robot that wandered round one
        spot for a whole task keeps the way it came there, not a knot of that spot."""
        t = self.trail
        if len(t):
            near = np.flatnonzero(np.hypot(t[:, 0] - x, t[:, 1] - y) < TRAIL_SPACING_M)
            if len(near):
                self.trail = t[:int(near[0]) + 1]
                return
        self.trail = np.concatenate([t, [(x, y)]])

    def _retrace_rule(self, s: Situation) -> Ruling:
        """The authors' GetOut: four quarter turns right where it is confined, then the trail back."""
        self._remember(s)
        if s.step_in_task <= self.last_step_in_task or s.target != self.target:  # a new target, a restarted task
            self.route, self.views, self.quiet_until = [], [], -1
        self.last_step_in_task, self.target = s.step_in_task, s.target
        self.views = [v for v in self.views if v.step >= s.view.step - 3][-3:] + [s.view]
        self._count_quarters(s)
        going = self._retracing(s)
        if going is not None:
            return self._taken(s, going)
        if s.step_in_task < self.quiet_until or not self.confined(s):
            return Ruling()
        if self.quarters >= 4:
            self.quarters = 0
            self.route = self._retrace_from_here(s)
            self.retrace_from = (s.pose.x, s.pose.y)
            self.escape_left = self.params.retrace_decisions
            going = self._retracing(s)
            if going is not None:
                return self._taken(s, going)
            return self._taken(s, self._toward_room(s))  # no way back (it has not moved since it began): ours
        return self._taken(s, self._quarter(s, "right", f"confined: turn right a quarter ({self.quarters + 1} of 4)"))

    def _count_quarters(self, s: Situation) -> None:
        """How many of the robot's last actions in a row were right turns by the largest rotation
        (whichever rule chose them: the authors' GetOut reads the task's previous decisions):
        the action before this view is `previous`; the ones before it are known when GetOut was
        asked then, or chose them itself."""
        n = s.view.step
        quarter = s.previous is not None and s.previous == self._largest(s, "right")
        if self.known_step == n - 2:
            self.quarters = self.quarters + 1 if quarter else 0
        elif self.known_step != n - 1:
            self.quarters = 1 if quarter else 0
        self.known_step = n - 1

    def _taken(self, s: Situation, ruling: Ruling) -> Ruling:
        """A binding mandate is the action taken at this step: count it."""
        if ruling.binding and ruling.mandate is not None:
            self.known_step = s.view.step
            self.quarters = self.quarters + 1 if ruling.mandate == self._largest(s, "right") else 0
        return ruling

    def rule(self, s: Situation) -> Ruling:
        if self.params.retrace:
            return self._retrace_rule(s)
        if self.params.escape_m > 0:
            if s.step_in_task <= self.last_step_in_task:  # a new target (or a restarted task)
                self.escape = None
            self.last_step_in_task = s.step_in_task
            going = self._committed(s)
            if going is not None:
                return going
        if not self.confined(s):
            return Ruling()
        if self.params.escape_m > 0:
            going = self._escape(s)
            if going is not None:
                return going
        return self._toward_room(s)

    def _toward_room(self, s: Situation) -> Ruling:
        """Ours: turn toward the most open direction in view, or leave by the longest move when
        that is ahead, or turn a quarter when nothing is open."""
        turns = [a for a in s.actions if a.kind in ("left", "right")]
        if self.params.turns_override_vetoes and s.previous is not None and s.previous.kind in ("left", "right"):
            # its turns stand against NotOpposite, so it keeps turning the way it turned last (the
            # authors' GetOut only ever turns right): it never undoes its own turn and swings back and forth
            turns = [a for a in turns if a.kind == s.previous.kind]
        seen = [a for a in turns if in_field(s, turn_angle(s, a))]
        room = free_toward(s, [0.0] + [turn_angle(s, a) for a in seen])
        ahead, turned = float(room[0]), room[1:]
        best = int(np.argmax(turned)) if len(seen) else -1
        forwards = [a for a in s.actions if a.kind == "forward" and outcome_of(s, a).moved_m > 0.0]
        if ahead >= self.params.open_m and (best < 0 or ahead >= turned[best]) and forwards:
            action = max(forwards, key=lambda a: outcome_of(s, a).moved_m)
            return Ruling(mandate=action, reason=f"confined: open ahead ({ahead:.1f} m)")
        binding = self.params.turns_override_vetoes
        if best >= 0 and turned[best] >= self.params.open_m:
            return Ruling(mandate=seen[best], reason=f"confined: turn toward {turned[best]:.1f} m of room",
                          binding=binding)
        if not turns:
            return Ruling()
        quarter = min(turns, key=lambda a: (abs(abs(turn_angle(s, a)) - math.pi / 2),
                                            -float(free_toward(s, [turn_angle(s, a)])[0]), a.kind))
        return Ruling(mandate=quarter, reason="confined and nothing open in view: turn 90 degrees", binding=binding)
