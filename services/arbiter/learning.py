"""Learning the spatial model in travel (IV: "SemaFORR continues to modify its skeleton after
exploration, when it visits targets"; the pieces are the authors' code's, see
`shared/notes/semaforr-reference.md`, "Spatial model learned during travel"). Pure: arrays in,
`shared.spatial` data out; the Navigator calls `learn_model` once per target, never per decision.

- Exits (`exits_of_path`): where a target's path leaves a region's circle, and the region it
  enters next (the same stays `services.explorer.skeleton.transitions` reads edges from).
- Doors (`doors_of`): a region's exits sorted around its circle, neighbours closer than a gap
  along the circle grouped into one.
- Trails (`clean_trail`): a target's path cut down to markers, each the farthest later point of
  the path that the laser view at the marker sees with the body's width clear (`sees`).
- Conveyors (`conveyor_counts`): a grid over the footprint counting, for each cell, the trails
  whose marker polyline passes through it (each trail once per cell; `segment_cells`).
- Merged regions (`merge_regions`): regions whose circles overlap, each group kept as its
  largest member. `grow_regions` already shrinks every new circle to the gap it leaves, so the
  skeleton's regions never overlap and this changes nothing unless `merge_within_m` > 0 lets
  near-touching circles count as overlapping (behind `navigation.merge_regions`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from services.explorer.skeleton import Region, _inside_intervals
from shared.spatial import Conveyors, Door, Exit, SpatialModel, Trail


@dataclass
class TargetPath:
    """One target's travel, as the Navigator saw it: every position from where it began to where
    it ended (N, 2), and the laser view at each (headings (N,), ranges (N, B)), laid out as
    `angle_min + k * angle_increment`."""

    target: tuple[float, float]
    xy: np.ndarray
    theta: np.ndarray
    ranges: np.ndarray
    angle_min: float
    angle_increment: float


# -- exits ------------------------------------------------------------------------------------------

def exits_of_path(path: np.ndarray, regions: list[Region]) -> list[Exit]:
    """Where the path left a region (a point on its circle) and the region it entered next (-1:
    it entered none before the path ended). Leaving a region and coming back to it, with no
    other region between, is no way out and leaves no exit."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    stays = _inside_intervals(path, regions)
    out = []
    for k, (_, end, r) in enumerate(stays):
        if end >= len(path) - 1 - 1e-9:
            continue  # still inside when the path ended: it did not leave
        to = stays[k + 1][2] if k + 1 < len(stays) else -1
        if to == r:
            continue
        i = min(int(math.floor(end)), len(path) - 2)
        p = path[i] + (end - i) * (path[i + 1] - path[i])
        out.append(Exit(round(float(p[0]), 6), round(float(p[1]), 6), int(r), int(to)))
    return out


# -- doors ------------------------------------------------------------------------------------------

def doors_of(exits: list[Exit], regions: list[Region], gap_m: float) -> list[Door]:
    """Each region's exits grouped into doors: sorted by angle around the centre, neighbours no
    more than `gap_m` apart along the circle share a door (the circle wraps around). A door is
    its arc's middle point on the circle, the arc's length and its exits."""
    doors = []
    by_region: dict[int, list[int]] = {}
    for k, e in enumerate(exits):
        by_region.setdefault(e.region, []).append(k)
    for r in sorted(by_region):
        reg = regions[r]
        ks = by_region[r]
        ang = np.array([math.atan2(exits[k].y - reg.y, exits[k].x - reg.x) for k in ks])
        order = np.argsort(ang, kind="stable")
        ang, ks = ang[order], [ks[i] for i in order]
        gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * math.pi])) * reg.radius  # gap after each exit
        breaks = np.flatnonzero(gaps > gap_m)
        if len(breaks) == 0:  # every gap is small: the exits go all round, one door
            groups = [list(range(len(ks)))]
        else:
            start = (breaks[-1] + 1) % len(ks)  # a group starts after a wide gap
            groups, cur = [], []
            for step in range(len(ks)):
                i = (start + step) % len(ks)
                cur.append(i)
                if gaps[i] > gap_m:
                    groups.append(cur)
                    cur = []
        for g in groups:
            a0 = ang[g[0]]
            span = float(sum(gaps[i] for i in g[:-1]))  # along the circle, metres
            mid = a0 + 0.5 * span / reg.radius
            doors.append(Door(r, round(reg.x + reg.radius * math.cos(mid), 6),
                              round(reg.y + reg.radius * math.sin(mid), 6), round(span, 6),
                              tuple(sorted(ks[i] for i in g))))
    return doors


# -- trails -----------------------------------------------------------------------------------------

def sees(origin: np.ndarray, theta: float, ranges: np.ndarray, angle_min: float, angle_increment: float,
         points: np.ndarray, half_width_m: float, margin_m: float = 0.0) -> np.ndarray:
    """Which points the view at `origin` (heading `theta`) sees with a body of `half_width_m`
    clear: every beam within the angle the body subtends at the point's distance d, around the
    bearing to it, reaches at least d + `margin_m`. A point beyond the scan's arc is not seen; one
    within the body's half-width of the origin always is. Vectorised over points and beams."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    d = np.hypot(pts[:, 0] - origin[0], pts[:, 1] - origin[1])
    bearing = np.arctan2(pts[:, 1] - origin[1], pts[:, 0] - origin[0]) - theta
    bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
    half = np.arctan2(half_width_m, np.maximum(d, 1e-9))
    n = len(ranges)
    lo = np.ceil((bearing - half - angle_min) / angle_increment - 1e-9).astype(np.int64)
    hi = np.floor((bearing + half - angle_min) / angle_increment + 1e-9).astype(np.int64)
    centre = np.rint((bearing - angle_min) / angle_increment).astype(np.int64)
    in_arc = (centre >= 0) & (centre < n)
    lo, hi = np.clip(lo, 0, n - 1), np.clip(hi, 0, n - 1)
    hi = np.maximum(hi, lo)
    beams = np.arange(n)
    cone = (beams[None, :] >= lo[:, None]) & (beams[None, :] <= hi[:, None])
    reach = np.where(cone, np.asarray(ranges, dtype=np.float64)[None, :], np.inf).min(axis=1)
    return (d <= half_width_m) | (in_arc & (reach >= d + margin_m))


def clean_trail(tp: TargetPath, half_width_m: float, margin_m: float = 0.0) -> Trail:
    """The path cut down to markers that each see the next: from the first point, the next marker
    is the farthest later point the views at the current marker's position see (every view taken
    there counts: the robot may have turned on the spot); when none does, the next point of the
    path. The path's last point is always the last marker."""
    xy = np.asarray(tp.xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        return Trail(tp.target, ())
    keep = np.concatenate([[True], np.any(xy[1:] != xy[:-1], axis=1)])  # one point per place
    first = np.flatnonzero(keep)
    last_of = np.concatenate([first[1:] - 1, [len(xy) - 1]])
    pts = xy[first]
    markers = [0]
    i = 0
    while i < len(pts) - 1:
        later = pts[i + 1:]
        seen = np.zeros(len(later), dtype=bool)
        for v in range(first[i], last_of[i] + 1):  # every view taken at this place
            seen |= sees(pts[i], float(tp.theta[v]), tp.ranges[v], tp.angle_min, tp.angle_increment, later,
                         half_width_m, margin_m)
        hits = np.flatnonzero(seen)
        i = i + 1 + (int(hits[-1]) if len(hits) else 0)
        markers.append(i)
    return Trail(tuple(map(float, tp.target)),
                 tuple((round(float(pts[m, 0]), 6), round(float(pts[m, 1]), 6)) for m in markers))


# -- conveyors --------------------------------------------------------------------------------------

def segment_cells(a: np.ndarray, b: np.ndarray, x0: float, y0: float, cell_m: float) -> np.ndarray:
    """The grid cells (i, j) a polyline's segments pass through, (M, 2), with repeats: each
    segment is cut where it crosses a grid line, and each piece's middle names its cell. Exact
    up to pieces shorter than 1e-12 of a segment (a line through a cell's corner)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    if len(a) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    ga, gb = (a - (x0, y0)) / cell_m, (b - (x0, y0)) / cell_m
    ts = [np.zeros(len(a)), np.ones(len(a))]
    seg_of = [np.arange(len(a)), np.arange(len(a))]
    for axis in (0, 1):
        lo = np.floor(np.minimum(ga[:, axis], gb[:, axis])).astype(np.int64) + 1
        hi = np.ceil(np.maximum(ga[:, axis], gb[:, axis])).astype(np.int64) - 1
        n = np.maximum(hi - lo + 1, 0)
        seg = np.repeat(np.arange(len(a)), n)
        line = np.repeat(lo, n) + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
        delta = (gb - ga)[seg, axis]
        ts.append((line - ga[seg, axis]) / delta)
        seg_of.append(seg)
    t, seg = np.concatenate(ts), np.concatenate(seg_of)
    order = np.lexsort((t, seg))
    t, seg = t[order], seg[order]
    same = seg[1:] == seg[:-1]
    t0, t1, s = t[:-1][same], t[1:][same], seg[:-1][same]
    long = t1 - t0 > 1e-12
    mid = 0.5 * (t0 + t1)[long]
    s = s[long]
    p = ga[s] + mid[:, None] * (gb - ga)[s]
    return np.floor(p).astype(np.int64)


def conveyor_counts(trails: list[Trail], x0: float, y0: float, nx: int, ny: int, cell_m: float) -> np.ndarray:
    """(nx, ny) counts: how many trails pass through each cell (a trail counts once per cell;
    a trail of one marker counts the cell it is in)."""
    counts = np.zeros((nx, ny), dtype=np.int64)
    for t in trails:
        m = np.asarray(t.markers, dtype=np.float64).reshape(-1, 2)
        if len(m) == 0:
            continue
        cells = segment_cells(m[:-1], m[1:], x0, y0, cell_m) if len(m) > 1 else \
            np.floor((m - (x0, y0)) / cell_m).astype(np.int64)
        ok = (cells[:, 0] >= 0) & (cells[:, 0] < nx) & (cells[:, 1] >= 0) & (cells[:, 1] < ny)
        flat = np.unique(cells[ok, 0] * ny + cells[ok, 1])
        counts.reshape(-1)[flat] += 1
    return counts


def conveyors_over(bounds, trails: list[Trail], cell_m: float) -> Conveyors:
    """The conveyor grid over the footprint `bounds` (xmin, ymin, xmax, ymax); without bounds, over
    the trails' extent on a lattice of `cell_m` from the origin (so a cell is the same cell
    whatever the trails)."""
    if bounds is None:
        m = np.array([p for t in trails for p in t.markers], dtype=np.float64).reshape(-1, 2)
        if len(m) == 0:
            return Conveyors(0.0, 0.0, cell_m, np.zeros((0, 0), dtype=np.int64))
        lo, hi = np.floor(m.min(axis=0) / cell_m) * cell_m, m.max(axis=0)
        bounds = (lo[0], lo[1], hi[0], hi[1])
    x0, y0, x1, y1 = map(float, bounds)
    nx, ny = max(1, math.ceil((x1 - x0) / cell_m)), max(1, math.ceil((y1 - y0) / cell_m))
    return Conveyors(x0, y0, cell_m, conveyor_counts(trails, x0, y0, nx, ny, cell_m))


# -- merged regions ---------------------------------------------------------------------------------

def merge_regions(regions: list[Region], within_m: float = 0.0) -> list[Region]:
    """Regions whose circles overlap (or come within `within_m` of each other), grouped
    transitively; each group is kept as its largest member (the earliest among equals), in the
    order of the list. A list without overlaps comes back unchanged."""
    n = len(regions)
    if n < 2:
        return list(regions)
    c = np.array([[r.x, r.y, r.radius] for r in regions])
    gap = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1]) - c[:, None, 2] - c[None, :, 2]
    touch = (gap < within_m) if within_m > 0 else (gap < -1e-9)
    np.fill_diagonal(touch, False)
    if not touch.any():
        return list(regions)
    parent = list(range(n))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for a, b in zip(*np.nonzero(np.triu(touch))):
        ra, rb = root(int(a)), root(int(b))
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    best: dict[int, int] = {}
    for k in range(n):
        g = root(k)
        if g not in best or regions[k].radius > regions[best[g]].radius:
            best[g] = k
    keep = sorted(best.values())
    return [regions[k] for k in keep]


# -- the whole model --------------------------------------------------------------------------------

def reached_its_target(trail: Trail, within_m: float) -> bool:
    """Whether a trail ends where its target counts as reached (its last marker is where the
    target's travel ended)."""
    if not trail.markers:
        return False
    x, y = trail.markers[-1]
    return math.hypot(x - trail.target[0], y - trail.target[1]) <= within_m


def learn_model(version: int, regions: list[Region], paths: list[np.ndarray], trails: list[Trail], bounds,
                door_gap_m: float, conveyor_cell_m: float, skeleton_version: int = 0,
                conveyors_reached_within_m: float | None = None) -> SpatialModel:
    """The model after a target: exits from every target's path ((N, 2) positions) over the
    regions as they are now (indices into this skeleton's regions), doors from them, conveyors
    from every trail, or, with `conveyors_reached_within_m`, only from the trails that reached
    their target (within that distance; the authors' code counts a trail into the conveyors
    only when its task succeeded)."""
    exits = [e for xy in paths for e in exits_of_path(xy, regions)]
    conveyed = trails if conveyors_reached_within_m is None else \
        [t for t in trails if reached_its_target(t, conveyors_reached_within_m)]
    return SpatialModel(version=version, exits=exits, doors=doors_of(exits, regions, door_gap_m),
                        trails=list(trails), conveyors=conveyors_over(bounds, conveyed, conveyor_cell_m),
                        skeleton_version=skeleton_version)
