"""The laser range finder: a fast kernel and the exact slow reference it is checked against.

The fast kernel is a one-dimensional depth buffer. From the robot's position, each wall segment
covers an interval of bearings, hence a run of consecutive beams. For every segment within
range we compute that run, expand (segment, beam) pairs with `np.repeat`, intersect each beam
with its segment exactly, and keep the nearest hit per beam with `np.minimum.at`. The work is
proportional to the segments within range plus the pairs (beams x walls each beam crosses),
not beams x all segments, and every range is the exact float64 ray-segment intersection.

With `jitter` (a per-beam angle error, under half a beam step), each beam is cast at its
nominal bearing plus its error: every run is widened by one beam on each side and each pair
is checked to meet its segment, so the ranges are still exact for the jittered bearings.
"""

from __future__ import annotations

import numpy as np

from shared.geometry import wrap_angle

TWO_PI = 2.0 * np.pi
_EPS_BEAM = 1e-9  # widen each segment's beam run by this fraction of a beam: a ray through a
#                   shared vertex hits one of the two pieces, never slips between them


class Laser:
    """Ranges from a pose to a fixed set of wall segments (metres, radians, REP-103)."""

    def __init__(self, segments: np.ndarray, angle_min: float, angle_increment: float,
                 beams: int, range_max: float, range_min: float = 0.0):
        seg = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
        self.ax, self.ay = seg[:, 0].copy(), seg[:, 1].copy()
        self.sx, self.sy = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
        self.bx, self.by = seg[:, 2].copy(), seg[:, 3].copy()
        self.mx, self.my = (self.ax + self.bx) / 2, (self.ay + self.by) / 2
        half = np.hypot(self.sx, self.sy) / 2
        self.cull2 = (range_max + half) ** 2  # a segment whose midpoint is farther cannot be seen
        self.angle_min = float(angle_min)
        self.angle_increment = float(angle_increment)
        self.beams = int(beams)
        self.range_max = float(range_max)
        self.range_min = float(range_min)
        self.relative = self.angle_min + self.angle_increment * np.arange(self.beams)

    @property
    def angle_max(self) -> float:
        return self.angle_min + (self.beams - 1) * self.angle_increment

    def scan(self, x: float, y: float, theta: float, jitter: np.ndarray | None = None) -> np.ndarray:
        """Ranges (float64, metres) for the pose; beams with no wall within range_max give range_max.
        `jitter`: each beam's angle error (radians, |error| < half a beam step), or None."""
        out = np.full(self.beams, self.range_max)
        dx, dy = self.mx - x, self.my - y
        near = np.flatnonzero(dx * dx + dy * dy < self.cull2)
        if near.size == 0:
            return out
        qx, qy = self.ax[near] - x, self.ay[near] - y
        a0 = np.arctan2(qy, qx)
        a1 = np.arctan2(self.by[near] - y, self.bx[near] - x)
        span = wrap_angle(a1 - a0)  # signed sweep from endpoint A to B
        lo = wrap_angle(np.where(span >= 0, a0, a1) - theta)  # relative, [-pi, pi)
        hi = lo + np.abs(span)
        wraps = np.flatnonzero(hi > np.pi)  # the run crosses the bearing pi (behind the robot)
        if wraps.size:
            near = np.concatenate([near, near[wraps]])
            lo = np.concatenate([lo, lo[wraps] - TWO_PI])
            hi = np.concatenate([hi, hi[wraps] - TWO_PI])
        first = np.ceil((lo - self.angle_min) / self.angle_increment - _EPS_BEAM).astype(np.int64)
        last = np.floor((hi - self.angle_min) / self.angle_increment + _EPS_BEAM).astype(np.int64)
        if jitter is not None:  # a jittered beam may cross into its neighbour's run
            first -= 1
            last += 1
        np.maximum(first, 0, out=first)
        np.minimum(last, self.beams - 1, out=last)
        count = last - first + 1
        keep = np.flatnonzero(count > 0)
        if keep.size == 0:
            return out
        near, first, count = near[keep], first[keep], count[keep]
        total = int(count.sum())
        pair_seg = np.repeat(np.arange(near.size), count)
        beam = first[pair_seg] + (np.arange(total) - (np.cumsum(count) - count)[pair_seg])
        seg = near[pair_seg]
        heading = theta + self.relative + (0.0 if jitter is None else np.asarray(jitter, dtype=np.float64))
        cos_b, sin_b = np.cos(heading)[beam], np.sin(heading)[beam]
        sx, sy = self.sx[seg], self.sy[seg]
        # ray P + t d meets segment A + u s: t = cross(A - P, s) / cross(d, s)
        numer = (self.ax[seg] - x) * sy - (self.ay[seg] - y) * sx
        denom = cos_b * sy - sin_b * sx
        with np.errstate(divide="ignore", invalid="ignore"):
            t = numer / denom
        t[~(t > 0.0)] = np.inf  # parallel beams and hits behind the origin
        if jitter is not None:  # the widened runs hold pairs whose beam misses the segment
            with np.errstate(divide="ignore", invalid="ignore"):
                u = ((self.ax[seg] - x) * sin_b - (self.ay[seg] - y) * cos_b) / denom
            t[~((u >= 0.0) & (u <= 1.0))] = np.inf
        np.minimum.at(out, beam, t)
        if self.range_min > 0:
            np.maximum(out, self.range_min, out=out)
        return out


def reference_scan(segments: np.ndarray, x: float, y: float, theta: float, angle_min: float,
                   angle_increment: float, beams: int, range_max: float,
                   jitter: np.ndarray | None = None) -> np.ndarray:
    """Exact ray-segment intersection, one beam at a time against every segment (slow)."""
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    ax, ay = seg[:, 0] - x, seg[:, 1] - y
    sx, sy = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
    out = np.full(beams, float(range_max))
    for i in range(beams):
        a = theta + angle_min + i * angle_increment + (0.0 if jitter is None else float(jitter[i]))
        dx, dy = np.cos(a), np.sin(a)
        denom = dx * sy - dy * sx
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (ax * sy - ay * sx) / denom
            u = (ax * dy - ay * dx) / denom
        hit = (denom != 0) & (t > 0) & (u >= 0) & (u <= 1)
        if hit.any():
            out[i] = min(float(range_max), float(t[hit].min()))
    return out
