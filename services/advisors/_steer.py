"""Geometry the advisors share: bearings, what the view can see, and heading for a point.

Not an advisor (nothing here registers); every function reads only the `Situation`.
"""

from __future__ import annotations

import math

import numpy as np

from shared.geometry import wrap_angle
from shared.messages import Action
from shared.perception import free_distances

from .base import Outcome, Situation


def bearing(x: float, y: float, theta: float, point: tuple[float, float]) -> float:
    """Angle of `point` seen from (x, y) facing `theta`, in [-pi, pi) (`wrap_angle`)."""
    return wrap_angle(math.atan2(point[1] - y, point[0] - x) - theta)


def in_field(s: Situation, direction: float) -> bool:
    """Whether a robot-frame direction lies within the laser's arc."""
    return s.view.angle_min - 1e-9 <= direction <= s.view.angle_max + 1e-9


def free_toward(s: Situation, directions) -> np.ndarray:
    """How far the body can travel in each robot-frame direction, from this view alone."""
    return free_distances(s.view, s.body.radius_m, np.asarray(directions, dtype=np.float64))


def outcome_of(s: Situation, action: Action) -> Outcome:
    return s.outcomes[s.actions.index(action)]


def outcomes_for(s: Situation, actions: list[Action]) -> list[Outcome]:
    index = {a: k for k, a in enumerate(s.actions)}
    return [s.outcomes[index[a]] for a in actions]


def turn_angle(s: Situation, action: Action) -> float:
    """Signed rotation of a turn (left positive); 0 for forward moves and pause."""
    if action.kind == "left":
        return s.body.rotate_rad[action.size]
    if action.kind == "right":
        return -s.body.rotate_rad[action.size]
    return 0.0


def visible(s: Situation, point: tuple[float, float], slack_m: float) -> tuple[bool, float, float]:
    """(in sight and reachable, bearing, distance): the point lies within the laser's arc and the
    body's free run toward it reaches it (less `slack_m`)."""
    p = s.pose
    dist = math.hypot(point[0] - p.x, point[1] - p.y)
    b = bearing(p.x, p.y, p.theta, point)
    if dist < 1e-9:
        return True, 0.0, 0.0
    if not in_field(s, b):
        return False, b, dist
    return bool(free_toward(s, [b])[0] >= dist - slack_m), b, dist


def head_for(s: Situation, b: float, dist: float) -> tuple[Action | None, str]:
    """The action that best heads for a point at bearing `b`, `dist` away: the rotation that most
    reduces a bearing error above half the smallest rotation, else the longest unblocked forward
    move that does not overshoot (the shortest unblocked one when every move would)."""
    half = min(s.body.rotate_rad) / 2.0
    if abs(b) > half:
        turns = [a for a in s.actions if a.kind in ("left", "right")]
        if turns:
            best = min(turns, key=lambda a: abs(wrap_angle(b - turn_angle(s, a))))
            return best, f"turn {math.degrees(b):+.0f} deg off"
    forwards = [(s.body.forward_m[a.size], a) for a in s.actions
                if a.kind == "forward" and not outcome_of(s, a).blocked]
    if not forwards:
        return None, "no unblocked forward move"
    fitting = [fa for fa in forwards if fa[0] <= dist + 1e-9]
    length, action = max(fitting, key=lambda fa: fa[0]) if fitting else min(forwards, key=lambda fa: fa[0])
    return action, f"{length:g} m toward it, {dist:.2f} m away"
