"""A target's plan through the robot's own sensed map, when it is shorter than the skeleton's (ours).

The skeleton planner's plan (IV) joins region centres, so its first leg runs from where the robot
stands to the start region's centre and its last from the target region's centre to the target,
whatever lies between; when no region contains or sees the target, the last region is only the
nearest well-connected one, and the way from it to the target can be long. The sensed map
(`SensedMap`: cells the robot's laser crossed, kept `clearance_m` clear of cells it hit) knows the
floor cell by cell wherever the robot has looked. So when a target begins, its cheapest way
through the sensed map is laid out as waypoints `spacing_m` apart, and it replaces the plan if it
is shorter than the plan with its two straight end legs (a lower bound on what following the plan
costs). The way keeps the body's centre `clearance_m` from every wall cell, at least the body's
radius: the sensed map's own routes (FindAWay's) keep less, and a way through a gap narrower than
the body is no shortcut. Only a way that runs through seen cells counts, apart from its last `unseen_tail_m`
before the target: a way through unseen cells may meet a wall, a way through seen ones is known
to fit the body. Pure: the sensed map and the plan in, a plan out.
"""

from __future__ import annotations

import math

import numpy as np

from services.planner.core import Plan

from .following import path_length


def plan_length(plan: Plan | None, start: tuple[float, float], target: tuple[float, float]) -> float:
    """What following the plan costs at least: the straight first leg, the plan, the straight last leg."""
    if plan is None or not plan.waypoints:
        return math.inf
    wps = plan.waypoints
    return math.dist(start, wps[0]) + path_length(wps) + math.dist(wps[-1], target)


def spaced(points: list[tuple[float, float]], spacing_m: float) -> list[tuple[float, float]]:
    """Points along a polyline `spacing_m` apart by arc length (the first point left out, the
    last kept)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return [tuple(map(float, q)) for q in p[1:]]
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    marks = np.arange(spacing_m, arc[-1], spacing_m)
    k = np.searchsorted(arc, marks - 1e-9)
    out = [(float(p[i, 0]), float(p[i, 1])) for i in k]
    last = (float(p[-1, 0]), float(p[-1, 1]))
    if not out or math.dist(out[-1], last) > 1e-9:
        out.append(last)
    return out


def sensed_plan(sensed, start: tuple[float, float], target: tuple[float, float], plan: Plan | None,
                within_m: float, spacing_m: float, unseen_tail_m: float, clearance_m: float,
                version: int) -> Plan | None:
    """The plan along the sensed map's way to within `within_m` of the target, or None when there
    is no such way through seen cells (but its last `unseen_tail_m`) or it is not shorter than `plan`."""
    route = sensed.route(start, target, within_m, clearance_m)
    if not route or len(route) < 2:
        return None
    pts = np.asarray(route, dtype=np.float64)
    rows, cols = sensed.cell_of(pts[:, 0], pts[:, 1])
    unseen = ~sensed.seen[rows, cols]
    tail = np.hypot(pts[:, 0] - target[0], pts[:, 1] - target[1]) <= unseen_tail_m
    if bool((unseen & ~tail).any()):
        return None
    length = path_length(route)
    if length >= plan_length(plan, start, target):
        return None
    return Plan(spaced(route, spacing_m), [], "sensed", "sensed", length, version)
