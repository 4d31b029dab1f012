"""The linear and rotation forms of a tier-3 advisor (the authors' catalogue: "each has a linear
and a rotation form"), shared by UnlikelyField, Convey, Trailer and LeastAngle.

A `TwoForms` voter judges only the actions of its form: the linear form forward moves, the
rotation form turns. It scores those (`judge`) and gives every other action the *minimum* of
its scores: its neutral comment.

Why the minimum. The arbiter normalises each advisor's comments over the surviving actions, its
lowest to 0 and its highest to 10. An action given the judged minimum normalises to 0 (also
when the judged action it likes least was vetoed: the rest then sit below every surviving one),
which is what an action gets in FORR's sum from an advisor that did not comment on it, and the
actions the advisor does not judge all get the same value, so it never moves the vote among
them. The mean
would also leave them tied, but it would rank them above the forward moves it likes least: a
linear form would argue "turn rather than make this move", a judgement of turns it does not
make. With the minimum a form only ever argues for the actions it judges, and the two forms of
one advisor, run together with equal weights, push equally hard (10 for the best move, 10 for
the best turn). When a form has no opinion (no model, nothing relevant in it) every action gets
the same comment, which normalises to 0: no influence.

Where an action leaves the robot, for a form to judge:
- linear: the forward move's predicted outcome (`Situation.outcomes`, clipped at what the view
  shows ahead);
- rotation: the new heading, and the point the body could reach along it, up to a look-ahead
  (the authors' code predicts a turn as "turn, then look ahead up to 1.6 m"). A heading outside
  the laser's arc shows nothing: its point is the robot's own position.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from typing import ClassVar

import numpy as np

from shared.geometry import wrap_angle
from shared.messages import Action

from .base import Outcome, Situation, Voter
from ._model import once_per_decision
from ._steer import bearing, free_toward, in_field, outcomes_for, turn_angle

LINEAR, ROTATION = "linear", "rotation"


def judged_by(form: str, action: Action) -> bool:
    return action.kind == "forward" if form == LINEAR else action.kind in ("left", "right")


class TwoForms(Voter):
    """A tier-3 voter in one of its two forms (`form`, set by each registered subclass).

    With `advisors.tier3_mode: authors` (their tier 3 as it runs) the linear form is silent and
    the rotation form judges every action, each at its expected position (`expected_outcomes`),
    by the linear form's measure."""

    form: ClassVar[str] = LINEAR

    def comment(self, s: Situation, actions) -> np.ndarray:
        out = np.zeros(len(actions))
        if s.expect == "authors":
            if self.form == LINEAR:
                return out
            scores = self.judge(s, list(actions))
            return out if scores is None else np.asarray(scores, dtype=np.float64)
        mine, theirs = _of_form(self.form, actions)
        if not mine:
            return out
        scores = self.judge(s, theirs)
        if scores is None:
            return out
        scores = np.asarray(scores, dtype=np.float64)
        out[:] = float(scores.min())  # neutral: see the module's docstring
        out[mine] = scores
        return out

    @abstractmethod
    def judge(self, s: Situation, actions: list[Action]) -> np.ndarray | None:
        """One score per action of this form (all forward moves, or all turns), higher better;
        None when the advisor has no opinion in this situation."""


_FORM_OF: dict[str, tuple] = {}  # form -> (the actions asked last, as a tuple; their places of the form; those actions)


def _of_form(form: str, actions) -> tuple[list[int], list[Action]]:
    """The places and the actions of a list that a form judges: every voter asks this of the
    panel's one action list, decision after decision (the same action objects, so the tuples
    compare equal by identity, without a field compared)."""
    key = tuple(actions)
    last = _FORM_OF.get(form)
    if last is None or last[0] != key:
        mine = [k for k, a in enumerate(actions) if judged_by(form, a)]
        last = _FORM_OF[form] = (key, mine, [actions[k] for k in mine])
    return last[1], last[2]


def turn_runs(s: Situation, actions: list[Action], look_ahead_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(new headings, free runs): each turn's heading in the world frame, and how far the body
    could travel along it in this view, capped at `look_ahead_m` (0 outside the laser's arc).
    Every rotation form asks this of the same view: `free_distances` keeps each direction's run."""
    # the forms of several voters ask this of one decision's situation (the arrays are read, never written)
    return once_per_decision("turn_runs", s, (tuple(actions), float(look_ahead_m)),
                             lambda: _turn_runs(s, actions, look_ahead_m))


def _turn_runs(s: Situation, actions: list[Action], look_ahead_m: float) -> tuple[np.ndarray, np.ndarray]:
    angles = np.array([turn_angle(s, a) for a in actions], dtype=np.float64)
    free = np.zeros(len(actions))
    seen = np.array([in_field(s, float(t)) for t in angles], dtype=bool)
    if seen.any():
        free[seen] = free_toward(s, angles[seen])
    return s.pose.theta + angles, np.minimum(free, look_ahead_m)


def authors_look_ahead(s: Situation) -> float:
    """How far the authors' code looks along a turn's new heading: the second-longest forward move
    (AgentState::afterAngularMove: move[numMoves - 2], 1.6 m), or the shortest when there are two."""
    f = s.body.forward_m
    return float(f[-2] if len(f) > 2 else f[0])


def heading_first(previous: Action | None) -> bool:
    """With `advisors.tier3_mode: alternate`, whether this decision's vote chooses a heading first
    (after a forward move, a pause or nothing) rather than a move (after a turn)."""
    return previous is None or previous.kind not in ("left", "right")


def expected_outcomes(s: Situation, pause_looks_ahead: bool = False) -> list:
    """Where each action of `s` leaves the robot as the authors' tier 3 expects it
    (AgentState::getExpectedPositionAfterAction): a forward move at its predicted outcome, a turn
    at the body's free run along its new heading up to `authors_look_ahead` (a heading outside
    the laser's arc: where it stands), pause where it stands, or, with `pause_looks_ahead`
    (pause standing for "no turn" while the vote chooses a heading, their rotation by 0), along
    the current heading as a turn would be."""
    turns = [k for k, a in enumerate(s.actions) if a.kind in ("left", "right")
             or (pause_looks_ahead and a.kind == "pause")]
    out = list(s.outcomes)
    if turns:
        heading, run = turn_runs(s, [s.actions[k] for k in turns], authors_look_ahead(s))
        p = s.pose
        for k, th, r in zip(turns, heading.tolist(), run.tolist()):
            out[k] = Outcome(p.x + r * math.cos(th), p.y + r * math.sin(th), wrap_angle(th), r, False)
    return out


def ends(s: Situation, actions: list[Action], form: str, look_ahead_m: float) -> np.ndarray:
    """(n, 2) where each action of the form leaves the robot: a forward move's predicted
    outcome, or a turn's look-ahead point (`turn_runs`); with the authors' expectation every
    action's expected position (`expected_outcomes`)."""
    if form == LINEAR or s.expect == "authors":
        return once_per_decision("ends", s, tuple(actions), lambda: np.array(
            [(o.x, o.y) for o in outcomes_for(s, actions)], dtype=np.float64).reshape(-1, 2))
    heading, run = turn_runs(s, actions, look_ahead_m)
    p = s.pose
    return np.stack([p.x + run * np.cos(heading), p.y + run * np.sin(heading)], axis=1)


def toward(s: Situation, actions: list[Action], form: str, point: tuple[float, float]) -> np.ndarray:
    """How well each action heads for `point`: a forward move scores minus its outcome's
    distance from it, a turn minus the new heading's bearing error to it (radians)."""
    if form == LINEAR or s.expect == "authors":
        e = ends(s, actions, form, 0.0)
        return -np.hypot(e[:, 0] - point[0], e[:, 1] - point[1])
    p = s.pose
    return -np.array([abs(bearing(p.x, p.y, p.theta + turn_angle(s, a), point)) for a in actions])
