"""Stretches (III-A): long, thin, unobstructed areas of length at least d seen in one view.

A stretch is sought along headings `stretch_probe_step_rad` apart. Along each heading the view
says how far the robot's disc (plus a margin) could travel before touching a hit point; a run
of neighbouring headings that all reach d is one stretch. Its axis is the run's longest
heading, its length that heading's free distance, its average length the mean laser range
within a degree of that heading, and its
width the free space across the axis over its middle half (nearest hits left and right).

Similarity uses Allen's interval relations (Allen 1983) between the stretches' projections on
a common axis: two stretches are similar when their axes lie within 1 m of each other and the
relation is one of those with an overlap of at least 1/3 of their mean length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.config import ExplorerConfig
from shared.geometry import wrap_angle
from shared.messages import Pose, View
from shared.perception import free_distances, free_distances_offsets, scan_points


@dataclass(frozen=True)
class Stretch:
    """A stretch in the world frame: from `start` (x, y) along `direction` for `length` metres."""

    start: tuple[float, float]
    direction: float
    length: float
    width: float
    average_length: float

    @property
    def end(self) -> tuple[float, float]:
        return (self.start[0] + self.length * math.cos(self.direction),
                self.start[1] + self.length * math.sin(self.direction))

    @property
    def midpoint(self) -> tuple[float, float]:
        return (self.start[0] + 0.5 * self.length * math.cos(self.direction),
                self.start[1] + 0.5 * self.length * math.sin(self.direction))

    def points(self) -> list[tuple[float, float]]:
        """Start, midpoint and end: where III-A's third condition looks in the passage grid."""
        return [self.start, self.midpoint, self.end]


@dataclass(frozen=True)
class Candidate:
    """A stretch and its start: the pose from which it was detected (III-A)."""

    stretch: Stretch
    pose: Pose
    step: int  # the decision point (view number) that glimpsed it
    features: tuple[float, ...] = ()
    front: bool = False  # went to the front of the list (average length > 2d)
    open_space: bool = False  # seen from a view the room rule called a room, listed on an open floor
    retries: int = 0  # times listed again after a trip toward its start gave up (ours)


def probe_headings(view: View, cfg: ExplorerConfig) -> np.ndarray:
    """Headings (robot frame) to probe: the laser's field of view at the probe step."""
    lo, hi = view.angle_min, view.angle_min + view.angle_increment * (view.beams - 1)
    n = int(math.floor((hi - lo) / cfg.stretch_probe_step_rad)) + 1
    return lo + cfg.stretch_probe_step_rad * np.arange(n)


def _width_along(points: np.ndarray, heading: float, lo: float, hi: float, cap: float) -> float:
    """Free width across the axis `heading` between distances lo and hi: nearest hit left plus
    nearest hit right. (Hits on a wall seen at a grazing angle are far apart, so the window is
    the stretch's middle half rather than a slice at its midpoint.)"""
    c, s = math.cos(heading), math.sin(heading)
    along = points[:, 0] * c + points[:, 1] * s
    across = -points[:, 0] * s + points[:, 1] * c
    near = (along >= lo) & (along <= hi)
    left = across[near & (across > 0)]
    right = -across[near & (across < 0)]
    return float((left.min() if left.size else cap) + (right.min() if right.size else cap))


def _mean_range_about(view: View, heading: float, half_width: float = math.radians(1.0)) -> float:
    """Mean laser range within +-1 degree of the stretch's axis (7 beams: the authors' 'farthest
    7-beam mean'), what III-A's 'average length' is compared with 2d by."""
    near = np.abs(view.angles() - heading) <= half_width + 1e-9
    r = view.ranges_array()
    return float(r[near].mean()) if near.any() else 0.0


def find_stretches(view: View, radius: float, cfg: ExplorerConfig) -> list[Stretch]:
    """Every stretch in the view, longest first.

    Probes run from the robot and from points `stretch_offsets_m` to either side of it across
    each heading: a narrow side hallway whose axis passes between two decision points 0.8 m
    apart is still found. The stretch then starts at that point (within the robot's reach).
    """
    headings = probe_headings(view, cfg)
    probe = (0.5 * cfg.stretch_body_width_m if cfg.stretch_body_width_m > 0 else radius) + cfg.stretch_probe_margin_m
    points = scan_points(view)
    p = view.pose
    found: list[Stretch] = []
    offsets = [0.0, *cfg.stretch_offsets_m, *(-o for o in cfg.stretch_offsets_m)]
    table = free_distances_offsets(view, probe, headings, offsets)
    for offset, free in zip(offsets, table):
        long_enough = free >= cfg.stretch_min_m
        if not long_enough.any():
            continue
        # runs of consecutive headings that all reach d
        edges = np.diff(np.concatenate([[0], long_enough.astype(np.int8), [0]]))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        for a, b in zip(starts, stops):
            k = a + int(np.argmax(free[a:b]))
            heading = float(headings[k])
            length = float(free[k])
            # the probe's origin, offset across the heading, in the robot frame
            ox, oy = -offset * math.sin(heading), offset * math.cos(heading)
            if offset and math.hypot(ox, oy) > 0 and free_distances(
                    view, radius, np.array([math.atan2(oy, ox)]))[0] < abs(offset):
                continue  # the robot cannot step across to that origin
            shifted = points - [ox, oy]
            width = _width_along(shifted, heading, 0.25 * length, 0.75 * length, cap=view.range_max)
            start = (p.x + ox * math.cos(p.theta) - oy * math.sin(p.theta),
                     p.y + ox * math.sin(p.theta) + oy * math.cos(p.theta))
            stretch = Stretch(start=start, direction=wrap_angle(p.theta + heading), length=length, width=width,
                              average_length=_mean_range_about(view, heading))
            # keep one stretch per hallway: an offset probe of a stretch already found adds nothing
            if not any(similar(stretch, f, 1.0, 1.0 / 3.0) for f in found):
                found.append(stretch)
    found.sort(key=lambda s: -s.length)
    return found


# -- Allen's interval relations ----------------------------------------------------------------

ALLEN_RELATIONS = ("before", "meets", "overlaps", "starts", "during", "finishes", "equals",
                   "finished_by", "contains", "started_by", "overlapped_by", "met_by", "after")


def allen_relation(a: tuple[float, float], b: tuple[float, float], eps: float = 1e-6) -> str:
    """The one Allen relation that holds between intervals a = [a0, a1] and b = [b0, b1].

    End points closer than `eps` count as equal, so measured intervals meet and start together.
    """
    a0, a1 = sorted(a)
    b0, b1 = sorted(b)

    def eq(u, v):
        return abs(u - v) <= eps

    if a1 < b0 - eps:
        return "before"
    if b1 < a0 - eps:
        return "after"
    if eq(a1, b0) and not eq(a0, b1):
        return "meets"
    if eq(b1, a0) and not eq(a1, b0):
        return "met_by"
    if eq(a0, b0) and eq(a1, b1):
        return "equals"
    if eq(a0, b0):
        return "starts" if a1 < b1 else "started_by"
    if eq(a1, b1):
        return "finishes" if a0 > b0 else "finished_by"
    if a0 > b0 and a1 < b1:
        return "during"
    if a0 < b0 and a1 > b1:
        return "contains"
    return "overlaps" if a0 < b0 else "overlapped_by"


OVERLAPPING = {"overlaps", "starts", "during", "finishes", "equals", "finished_by", "contains", "started_by",
               "overlapped_by"}


def similar(s: Stretch, t: Stretch, within_m: float = 1.0, overlap: float = 1.0 / 3.0) -> bool:
    """III-A: within `within_m` of each other, and an overlapping Allen relation covering at least
    `overlap` of their mean length, measured along the first stretch's axis."""
    ux, uy = math.cos(s.direction), math.sin(s.direction)

    def project(p):
        dx, dy = p[0] - s.start[0], p[1] - s.start[1]
        return dx * ux + dy * uy, -dx * uy + dy * ux

    (ta0, _), (ta1, _) = project(s.start), project(s.end)
    (tb0, cb0), (tb1, cb1) = project(t.start), project(t.end)
    relation = allen_relation((ta0, ta1), (tb0, tb1))
    if relation not in OVERLAPPING:
        return False
    lo, hi = max(min(ta0, ta1), min(tb0, tb1)), min(max(ta0, ta1), max(tb0, tb1))
    if hi - lo < overlap * 0.5 * (s.length + t.length):
        return False
    # distance between the axes over the shared interval: t's offset across s at both ends of it
    def across_at(u):
        if abs(tb1 - tb0) < 1e-9:
            return abs(cb0)
        return abs(cb0 + (cb1 - cb0) * (u - tb0) / (tb1 - tb0))

    return max(across_at(lo), across_at(hi)) <= within_m
