"""The skeleton (III-C): regions, and edges labelled with their shortest transition.

Each passage is re-represented as a chain of *regions*: non-overlapping circles around the
decision points of its exploration, each as large as that view's nearest obstruction allows.
An edge joins two regions when the robot moved directly from one to the other without passing
through a third; its label is the shortest such transition: the distance travelled between the
two circumferences and the two *endpoints* where the robot crossed them.

`to_message` and `from_message` are the skeleton's one codec to and from `SkeletonUpdate`:
every service that sends or takes a skeleton goes through them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from shared.messages import EdgeMsg, RegionMsg, SkeletonUpdate


@dataclass(frozen=True)
class Region:
    x: float
    y: float
    radius: float
    passage: int = 0  # the passage whose exploration made it (0: learned during travel)
    step: int = -1  # the decision point (view number) it was built around; its view goes with it

    def contains(self, x: float, y: float) -> bool:
        return math.hypot(x - self.x, y - self.y) <= self.radius


@dataclass(frozen=True)
class Edge:
    a: int
    b: int
    distance: float
    endpoint_a: tuple[float, float]  # where the robot crossed region a's circumference
    endpoint_b: tuple[float, float]  # ... and region b's
    midpoint: tuple[float, float] | None = None  # halfway along the path between them (None: not known)


@dataclass
class Skeleton:
    regions: list[Region] = field(default_factory=list)
    edges: dict[tuple[int, int], Edge] = field(default_factory=dict)
    version: int = 0

    def graph(self) -> nx.Graph:
        g = nx.Graph()
        for k, r in enumerate(self.regions):
            g.add_node(k, x=r.x, y=r.y, radius=r.radius)
        for (a, b), e in self.edges.items():
            g.add_edge(a, b, distance=e.distance)
        return g

    def region_at(self, x: float, y: float, explored: bool = False) -> Region | None:
        """The first region, in the skeleton's order, whose circle holds (x, y) (its border
        included); with `explored`, only regions an exploration made (passage > 0), so regions
        learned during travel (passage 0) are passed over. None when no such region holds it.
        Regions do not overlap, so "first" only decides a point where two circles touch."""
        for r in self.regions:
            if (r.passage > 0 or not explored) and r.contains(x, y):
                return r
        return None

    def centres(self) -> np.ndarray:
        return np.array([[r.x, r.y, r.radius] for r in self.regions], dtype=np.float64).reshape(-1, 3)


def grow_regions(regions: list[Region], points: np.ndarray, passage: int, min_radius: float,
                 max_radius: float, steps: list[int] | None = None) -> list[Region]:
    """Add regions from decision points, in order: (N, 3) x, y, clearance (nearest obstruction),
    with each point's view number in `steps` (kept on the region, for visibility queries).

    A point already inside a region adds nothing; otherwise its circle is shrunk so it overlaps
    no region, and kept if still at least `min_radius`.
    """
    out = list(regions)
    centres = np.array([[r.x, r.y, r.radius] for r in out]).reshape(-1, 3)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    steps = list(steps) if steps is not None else [-1] * len(pts)
    for (x, y, clear), step in zip(pts, steps):
        radius = min(float(clear), max_radius)
        if len(centres):
            gap = np.hypot(centres[:, 0] - x, centres[:, 1] - y) - centres[:, 2]
            if gap.min() <= 0:
                continue  # inside an existing region
            radius = min(radius, float(gap.min()))
        if radius >= min_radius:
            out.append(Region(float(x), float(y), radius, passage, int(step)))
            centres = np.vstack([centres, [x, y, radius]])
    return out


def replace_regions(regions: list[Region], points: np.ndarray, min_radius: float, max_radius: float,
                    steps: list[int] | None = None) -> list[Region]:
    """Travel regions as the authors' code learns them (FORRRegionList::learnRegionsAndExits):
    each decision point, in order, is a circle of its clearance (capped at `max_radius`, kept if
    at least `min_radius`); it is dropped when it overlaps a region at least as large, else it
    joins and every smaller region it overlaps (learned in travel) goes. Unlike `grow_regions`,
    a circle is never shrunk to fit, so a hallway walked end to end leaves a few large circles,
    not a chain of small tangent ones. Regions an exploration made (passage > 0) are never
    removed: a circle that overlaps one is dropped (the skeleton HLC built stays as it was).
    Not done here: the authors also shrink a circle to what the views taken inside it see, and
    run the rule again backwards over the target's decision points."""
    out = list(regions)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    steps = list(steps) if steps is not None else [-1] * len(pts)
    for (x, y, clear), step in zip(pts, steps):
        radius = min(float(clear), max_radius)
        if radius < min_radius:
            continue
        if out:
            c = np.array([[r.x, r.y, r.radius, r.passage] for r in out])
            overlap = c[:, 2] + radius - np.hypot(c[:, 0] - x, c[:, 1] - y) > 0  # FORRRegion::doIntersect
            if np.any(overlap & ((c[:, 2] >= radius) | (c[:, 3] > 0))):
                continue
            out = [r for r, o in zip(out, overlap) if not o]
        out.append(Region(float(x), float(y), radius, 0, int(step)))
    return out


def _crossings(path: np.ndarray, c: np.ndarray, rad: np.ndarray, pairs: tuple | None = None):
    """(segment, region, t_in, t_out) of every path segment that enters a region's disc, with the
    fractions of the segment at which it enters and leaves. Only pairs whose segment comes
    near the disc are solved (a KD-tree on the centres finds them); `pairs=(seg, reg)` solves
    the given pairs, which is how the all-pairs reference checks the pruning."""
    p0, p1 = path[:-1], path[1:]
    if pairs is None:
        mid, half = 0.5 * (p0 + p1), 0.5 * np.hypot(*(p1 - p0).T)
        near = cKDTree(c).query_ball_point(mid, half + float(rad.max()) + 1e-6)
        seg = np.repeat(np.arange(len(near)), [len(n) for n in near])
        reg = np.fromiter((k for n in near for k in sorted(n)), dtype=np.int64, count=len(seg))
    else:
        seg, reg = pairs
    d = (p1 - p0)[seg]
    f = p0[seg] - c[reg]
    a = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    b = 2 * (d[:, 0] * f[:, 0] + d[:, 1] * f[:, 1])
    cc = f[:, 0] * f[:, 0] + f[:, 1] * f[:, 1] - rad[reg] ** 2
    disc = b * b - 4 * a * cc
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0))
        t_in = np.where(a > 0, (-b - sq) / (2 * a), np.where(cc <= 0, 0.0, np.inf))
        t_out = np.where(a > 0, (-b + sq) / (2 * a), np.where(cc <= 0, 1.0, -np.inf))
    t_in, t_out = np.clip(t_in, 0, 1), np.clip(t_out, 0, 1)
    inside = (disc >= 0) & (t_out > t_in) | ((a == 0) & (cc <= 0))
    return seg[inside], reg[inside], t_in[inside], t_out[inside]


def crossings_reference(path: np.ndarray, c: np.ndarray, rad: np.ndarray):
    """`_crossings` over every (segment, region) pair, without pruning."""
    s, r = np.meshgrid(np.arange(len(path) - 1), np.arange(len(c)), indexing="ij")
    return _crossings(path, c, rad, (s.ravel(), r.ravel()))


def _inside_intervals(path: np.ndarray, regions: list[Region]) -> list[tuple[float, float, int]]:
    """Time intervals (segment index + fraction) during which the path is inside each region."""
    if len(regions) == 0 or len(path) < 2:
        return []
    seg, reg, t_in, t_out = _crossings(path, np.array([[r.x, r.y] for r in regions]),
                                       np.array([r.radius for r in regions]))
    raw = sorted(zip(seg + t_in, seg + t_out, reg))
    merged: dict[int, list[list[float]]] = {}
    out: list[list] = []
    for start, end, r in raw:
        last = merged.get(r)
        if last and abs(last[-1][1] - start) < 1e-9:
            last[-1][1] = end  # the same stay continues across a path vertex
        else:
            item = [start, end, int(r)]
            merged.setdefault(r, []).append(item)
            out.append(item)
    out.sort(key=lambda i: i[0])
    return [(s, e, r) for s, e, r in out]


def transitions(path: np.ndarray, regions: list[Region]) -> dict[tuple[int, int], Edge]:
    """The shortest direct transition between every pair of regions the path moved between."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    stays = _inside_intervals(path, regions)
    if len(stays) < 2:
        return {}
    seg_len = np.hypot(*(path[1:] - path[:-1]).T)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])

    def at(times: list[float]) -> tuple[list[tuple[float, float]], list[float]]:
        """Where the path is at each time (segment index + fraction), and how far along it: every
        stay's ends at once, with the same operations on each as one at a time."""
        t = np.asarray(times, dtype=np.float64)
        k = np.minimum(np.floor(t).astype(np.int64), len(path) - 2)
        frac = t - k
        p = path[k] + frac[:, None] * (path[k + 1] - path[k])
        return list(zip(p[:, 0].tolist(), p[:, 1].tolist())), (cum[k] + frac * seg_len[k]).tolist()

    def along(length: float) -> tuple[float, float]:
        """The point of the path this far along it."""
        k = int(np.clip(np.searchsorted(cum, length, side="right") - 1, 0, len(path) - 2))
        frac = 0.0 if seg_len[k] <= 0 else min(1.0, (length - cum[k]) / seg_len[k])
        p = path[k] + frac * (path[k + 1] - path[k])
        return float(p[0]), float(p[1])

    exits, exit_lens = at([e for _, e, _ in stays[:-1]])
    entries, entry_lens = at([s for s, _, _ in stays[1:]])
    edges: dict[tuple[int, int], Edge] = {}
    for i, ((s0, e0, ra), (s1, e1, rb)) in enumerate(zip(stays[:-1], stays[1:])):
        if ra == rb:
            continue  # left and came back: no transition
        exit_pt, exit_len = exits[i], exit_lens[i]
        entry_pt, entry_len = entries[i], entry_lens[i]
        dist = max(0.0, entry_len - exit_len)
        a, b = (ra, rb) if ra < rb else (rb, ra)
        ea, eb = (exit_pt, entry_pt) if ra < rb else (entry_pt, exit_pt)
        if (a, b) not in edges or dist < edges[(a, b)].distance:
            edges[(a, b)] = Edge(a, b, dist, ea, eb, along(0.5 * (exit_len + entry_len)))
    return edges


def build_skeleton(previous: Skeleton | None, regions: list[Region], path: np.ndarray) -> Skeleton:
    """A skeleton over `regions` with edges from the whole path; the version moves on when it changed."""
    edges = transitions(path, regions)
    version = previous.version if previous else 0
    if previous is None or previous.regions != regions or previous.edges != edges:
        version += 1
    return Skeleton(regions=regions, edges=edges, version=version)


# -- the codec: a skeleton to and from its message ------------------------------------------------

RegionView = tuple[float, np.ndarray]  # the view a region was built around: heading (rad), float32 ranges


def to_message(skeleton: Skeleton, run_id: str, views: Callable[[int], RegionView | None] | None = None, *,
               step: int = 0, sim_time_s: float = 0.0, final: bool = False, laser=None) -> SkeletonUpdate:
    """The skeleton as a `SkeletonUpdate`. `views(step)` gives the view at the decision point a
    region was built around (None: the region travels without one); `laser` (anything with
    `angle_min`, `angle_increment` and `range_max`, e.g. a `View`) says how those views' beams
    are laid out; `step` and `sim_time_s` date the update."""
    regions = []
    for r in skeleton.regions:
        view = views(r.step) if views is not None else None
        if view is None:
            regions.append(RegionMsg(r.x, r.y, r.radius, r.passage, step=r.step))
        else:
            theta, ranges = view
            regions.append(RegionMsg(r.x, r.y, r.radius, r.passage, theta, ranges.astype("<f4").tobytes(), r.step))
    return SkeletonUpdate(
        run_id=run_id, version=skeleton.version, step=step, sim_time_s=sim_time_s, final=final, regions=regions,
        edges=[EdgeMsg(e.a, e.b, e.distance, *e.endpoint_a, *e.endpoint_b,
                       *(e.midpoint if e.midpoint is not None else (None, None))) for e in skeleton.edges.values()],
        angle_min=float(laser.angle_min) if laser is not None else 0.0,
        angle_increment=float(laser.angle_increment) if laser is not None else 0.0,
        range_max=float(laser.range_max) if laser is not None else 0.0)


def from_message(msg: SkeletonUpdate) -> tuple[Skeleton, list[RegionView | None]]:
    """The skeleton a message carries, and each region's view (None for a region sent without
    one), in the order of the regions. The ranges are copies: the skeleton outlives the payload."""
    regions = [Region(r.x, r.y, r.radius, r.passage, r.step) for r in msg.regions]
    edges = {(e.a, e.b): Edge(e.a, e.b, e.distance, (e.ax, e.ay), (e.bx, e.by),
                              (e.mx, e.my) if e.mx is not None and e.my is not None else None) for e in msg.edges}
    views = [(r.theta, np.frombuffer(r.ranges, dtype="<f4").copy()) if r.ranges else None for r in msg.regions]
    return Skeleton(regions=regions, edges=edges, version=msg.version), views
