"""Geometry the advisors share: bearings, what the view can see, and heading for a point.

Not an advisor (nothing here registers); every function reads only the `Situation`.
"""

from __future__ import annotations

import math

import numpy as np

from shared.geometry import wrap_angle
from shared.messages import Action, View
from shared.perception import free_distances, robust_ranges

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
    if actions is s.actions:
        return list(s.outcomes)
    if _PLACES[0] is not s:  # every voter asks this of one decision's situation: index its actions once
        _PLACES[:] = [s, {a: k for k, a in enumerate(s.actions)}]
    index = _PLACES[1]
    return [s.outcomes[index[a]] for a in actions]


_PLACES: list = [None, {}]  # the situation asked last (held), and each of its actions' place in it


def turn_angle(s: Situation, action: Action) -> float:
    """Signed rotation of a turn (left positive); 0 for forward moves and pause."""
    if action.kind == "left":
        return s.body.rotate_rad[action.size]
    if action.kind == "right":
        return -s.body.rotate_rad[action.size]
    return 0.0


def next_unvisited(s: Situation) -> int:
    """Index of the plan's first waypoint from `next_waypoint` on that the robot is not standing
    at (within `waypoint_visited_m` counts as visited); len(waypoints) when none is left."""
    p, k = s.pose, max(0, s.next_waypoint)
    while k < len(s.waypoints) and math.hypot(s.waypoints[k][0] - p.x,
                                              s.waypoints[k][1] - p.y) <= s.waypoint_visited_m:
        k += 1
    return k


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


def look_toward(s: Situation, points) -> None:
    """Compute at once the body's free runs toward several points in the laser's arc: the view's
    answers are kept per direction (`free_distances`), so `visible` then finds each of them (the
    same answers, one kernel call instead of one per point)."""
    p = s.pose
    ds = [b for b in (bearing(p.x, p.y, p.theta, q) for q in points) if in_field(s, b)]
    if len(ds) > 1:
        free_toward(s, ds)


def head_for(s: Situation, b: float, dist: float) -> tuple[Action | None, str]:
    """The action that best heads for a point at bearing `b`, `dist` away: the rotation that most
    reduces a bearing error above half the smallest rotation, else the longest unblocked forward
    move that does not overshoot (the shortest unblocked one when every move would).

    With `Situation.steer == "authors"` (AgentState::moveTowards): a turn once the bearing is off
    by more than the smallest rotation, the largest rotation toward it that does not pass it, and
    only actions the rules consulted before leave standing (`Situation.vetoed`)."""
    if s.steer == "authors":
        return _head_for_authors(s, b, dist)
    half = min(s.body.rotate_rad) / 2.0
    if abs(b) > half:
        turns = [a for a in s.actions if a.kind in ("left", "right")]
        if turns:
            best = min(turns, key=lambda a: abs(wrap_angle(b - turn_angle(s, a))))
            if _runs_free(s, turn_angle(s, best), dist) or not _runs_free(s, 0.0, dist):
                return best, f"turn {math.degrees(b):+.0f} deg off"
            # the heading nearest the bearing would stop the body at once (a jamb or a wall beside
            # a doorway barely wider than the body, met at the angle the turns allow) and this one
            # runs free toward the point: go on along it rather than turn into the wall
    elif not _runs_free(s, 0.0, dist):
        # ahead stops the body at once, though the bearing is within half a turn: the turn to the
        # other side of the bearing, if it runs free, is the way through
        side = [a for a in s.actions if a.kind == ("left" if b > 0 else "right")]
        if side:
            turn = min(side, key=lambda a: s.body.rotate_rad[a.size])
            if _runs_free(s, turn_angle(s, turn), dist):
                return turn, f"turn {math.degrees(b):+.0f} deg off: straight on meets a wall at once"
    return forward_toward(s, dist, frozenset())


def _runs_free(s: Situation, rel: float, dist: float) -> bool:
    """Whether the body, turned by `rel` (robot frame), could make at least the shortest forward
    move toward a point `dist` away (or reach it), by this view."""
    if not in_field(s, rel):
        return False
    need = min(dist, min(s.body.forward_m) + s.body.move_margin_m)
    return float(free_toward(s, [rel])[0]) >= need - 1e-9


def forward_toward(s: Situation, dist: float, vetoed: frozenset = frozenset()) -> tuple[Action | None, str]:
    """The longest unblocked forward move not in `vetoed` that does not overshoot `dist` (the
    shortest such move when every one would)."""
    forwards = [(s.body.forward_m[a.size], a) for a in s.actions
                if a.kind == "forward" and not outcome_of(s, a).blocked and a not in vetoed]
    if not forwards:
        return None, "no unblocked forward move" + (" left standing" if vetoed else "")
    fitting = [fa for fa in forwards if fa[0] <= dist + 1e-9]
    length, action = max(fitting, key=lambda fa: fa[0]) if fitting else min(forwards, key=lambda fa: fa[0])
    return action, f"{length:g} m toward it, {dist:.2f} m away"


def turn_short_of(s: Situation, b: float, vetoed: frozenset = frozenset()) -> Action | None:
    """The largest rotation toward bearing `b` that does not pass it, among those not in `vetoed`
    (AgentState::moveTowards); None when there is none."""
    kind = "left" if b > 0 else "right"
    short = [a for a in s.actions if a.kind == kind and s.body.rotate_rad[a.size] <= abs(b) + 1e-9
             and a not in vetoed]
    return max(short, key=lambda a: s.body.rotate_rad[a.size]) if short else None


def _head_for_authors(s: Situation, b: float, dist: float) -> tuple[Action | None, str]:
    if abs(b) > min(s.body.rotate_rad) + 1e-9:
        turn = turn_short_of(s, b, s.vetoed)
        if turn is None:
            return None, f"every turn short of {math.degrees(b):+.0f} deg is vetoed"
        return turn, f"turn {math.degrees(b):+.0f} deg off"
    return forward_toward(s, dist, s.vetoed)


def beams_reach(v: View, points, slack_m: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which points a view's laser sees from the pose it was taken at (within its arc, and the
    beam nearest the bearing reaching the point, less `slack_m`): (seen, bearings, distances).
    Any view, not only the decision's: GetOut's retrace asks the last few."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    p = v.pose
    dx, dy = pts[:, 0] - p.x, pts[:, 1] - p.y
    dist = np.hypot(dx, dy)
    b = (np.arctan2(dy, dx) - p.theta + np.pi) % (2.0 * np.pi) - np.pi
    seen = (b >= v.angle_min - 1e-9) & (b <= v.angle_max + 1e-9)
    ranges = robust_ranges(v)  # a lone short beam does not hide the point
    if len(ranges):
        beam = np.clip(np.rint((b - v.angle_min) / v.angle_increment).astype(int), 0, len(ranges) - 1)
        seen &= ranges[beam] >= dist - slack_m
    return seen, b, dist


def visible_points(s: Situation, points: np.ndarray, slack_m: float,
                   beams_only: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`visible` for many points at once: (in sight and reachable, bearings, distances). The
    beam nearest each point's bearing is checked first: a beam that stops short of the point
    stops the body short of it too, so only the points it passes cost a free-run query (and
    with `beams_only`, none does: in sight of the laser, the body's clearance not asked)."""
    seen, b, dist = beams_reach(s.view, points, slack_m)
    if seen.any() and not beams_only:
        k = np.flatnonzero(seen)
        seen[k] = free_toward(s, b[k]) >= dist[k] - slack_m
    seen |= dist < 1e-9
    return seen, b, dist
