"""A region's visibility from every view taken inside it, as the authors' code keeps it. Pure.

IV: "the planner first tries to find a region with visibility, where a view associated with that
region is able to detect the target". Ours (`planner.region_visibility: centre`) asks the one
view a region was built around. The authors' `FORRRegion` keeps instead a *visibility profile*:
360 bins of one degree around the region's centre, each the farthest laser end point, seen from
any pose inside the region, that lies in that bearing from the centre (`adjustVisibility`; 25 m
at most), merged by maximum when regions merge (`mergeVisibility`). A point is seen when it lies
within `planner.visible_within_m` (their 20 m) and any of the five bins around its bearing reach
at least as far (`visibleFromRegion`). With `planner.region_visibility: views` the explorer and the
arbiter fold every decision point's view into the profile of each region that contains it, and
send each profile as the region's view (`PROFILE` layout: bin b faces -pi + b degrees, from the
centre, heading 0), so the planner asks it as it asks a view, with the authors' rule.

It is a generous test: an end point seen from the edge of a region counts as seen from its
centre, whatever stands between.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BINS = 360
BIN_RAD = 2.0 * math.pi / BINS
SPAN = 2  # a point is seen when any bin within this many of its bearing's bin reaches it


@dataclass(frozen=True)
class ProfileLayout:
    """How a profile's bins are laid out, in the place of a laser's (`to_message` reads these)."""

    range_max: float
    angle_min: float = -math.pi
    angle_increment: float = BIN_RAD


def bin_of(angle) -> np.ndarray:
    """The bin (0 .. BINS-1) of a bearing from a region's centre (radians, any turn)."""
    return np.rint((np.asarray(angle, dtype=np.float64) + math.pi) / BIN_RAD).astype(np.int64) % BINS


def fold(profile: np.ndarray, cx: float, cy: float, poses: np.ndarray, ranges: np.ndarray,
         angle_min: float, angle_increment: float, range_max: float) -> None:
    """Fold views into one region's profile, in place: `poses` (N, 3) x, y, heading of each view,
    `ranges` (N, beams) its ranges. Each finite beam's end point lands in the bin of its bearing
    from the centre (cx, cy); the bin keeps the farthest, capped at `range_max`."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    r = np.asarray(ranges, dtype=np.float64).reshape(len(poses), -1)
    if not r.size:
        return
    a = poses[:, 2:3] + angle_min + angle_increment * np.arange(r.shape[1])
    ok = np.isfinite(r) & (r > 0)
    r = np.where(ok, np.minimum(r, range_max), 0.0)
    dx = poses[:, 0:1] + r * np.cos(a) - cx
    dy = poses[:, 1:2] + r * np.sin(a) - cy
    d = np.minimum(np.hypot(dx, dy), range_max)[ok]
    np.maximum.at(profile, bin_of(np.arctan2(dy, dx)[ok]), d.astype(profile.dtype))


def fold_reference(profile: np.ndarray, cx: float, cy: float, poses, ranges, angle_min: float,
                   angle_increment: float, range_max: float) -> None:
    """`fold`, one beam at a time (the slow form it is checked against)."""
    for (x, y, theta), row in zip(poses, ranges):
        for k, r in enumerate(row):
            if not math.isfinite(r) or r <= 0:
                continue
            r = min(float(r), range_max)
            a = theta + angle_min + angle_increment * k
            ex, ey = x + r * math.cos(a), y + r * math.sin(a)
            b = int(bin_of(math.atan2(ey - cy, ex - cx)))
            profile[b] = max(profile[b], min(math.hypot(ex - cx, ey - cy), range_max))


def sees(profile: np.ndarray, dist: float, bearing: float) -> bool:
    """`visibleFromRegion`: any bin within SPAN of the bearing's reaches `dist`."""
    b = int(bin_of(bearing))
    return bool(np.any(profile[[(b + k) % BINS for k in range(-SPAN, SPAN + 1)]] >= dist))


class RegionProfiles:
    """Each region's profile, by the step of the view it was built around (its identity)."""

    def __init__(self, profiles: dict[int, np.ndarray] | None = None):
        self.of: dict[int, np.ndarray] = dict(profiles or {})

    def fold_views(self, regions, poses: np.ndarray, ranges: np.ndarray, laser) -> None:
        """Fold views (`poses` (N, 3), `ranges` (N, beams), laid out as `laser`) into the profile
        of every region that contains the view's pose; a region met for the first time starts empty."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        if not len(poses) or not regions or laser is None:
            return
        ranges = np.asarray(ranges).reshape(len(poses), -1)
        for r in regions:
            inside = np.hypot(poses[:, 0] - r.x, poses[:, 1] - r.y) <= r.radius
            if not inside.any():
                continue
            p = self.of.get(r.step)
            if p is None:
                p = self.of[r.step] = np.zeros(BINS, dtype=np.float32)
            fold(p, r.x, r.y, poses[inside], ranges[inside], laser.angle_min, laser.angle_increment,
                 laser.range_max)

    def keep(self, previous, regions) -> None:
        """Only the profiles of `regions`. A region of `previous` that is gone first passes its
        profile on, by maximum, to each region left that overlaps it (`mergeVisibility`: the
        circle that replaced it, or the largest of a merged group)."""
        steps = {r.step for r in regions}
        for g in previous:
            p = self.of.get(g.step)
            if g.step in steps or p is None:
                continue
            for r in regions:
                if math.hypot(r.x - g.x, r.y - g.y) < r.radius + g.radius:
                    q = self.of.get(r.step)
                    self.of[r.step] = p.copy() if q is None else np.maximum(q, p)
        self.of = {s: p for s, p in self.of.items() if s in steps}

    def view(self, step: int):
        """The profile as a region's view for `to_message` (heading 0), or None."""
        p = self.of.get(step)
        return None if p is None else (0.0, p)
