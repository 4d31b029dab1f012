"""The physical ceiling of a task, for scoring runs: which targets the round body can reach at
all on the true map, and the shortest collision-free way to each from where the robot stood.

Evaluation only: the robot never sees the true map. Reachability is decided on the 2 cm body
space (`worlds.reach`); shortest ways are Dijkstra over that space pooled to 10 cm cells
(8-connected, so a way is at most 8% longer than the true shortest and never shorter than it
by more than a cell's diagonal), to within the success radius of the target, as the success
rule counts it. SPL (Anderson et al., 2018, "On evaluation of embodied navigation agents"):
the mean over targets of S * l / max(p, l), with S success, l the shortest way and p the
distance the robot travelled; here over the reachable targets only (l is undefined otherwise).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from services.advisors.sensed import _NEIGHBOURS
from shared.geometry import cell_centre, cell_index
from worlds.model import World
from worlds.reach import BodySpace, body_space, reachable

POOL = 5  # 2 cm cells per 10 cm cell
KEEP = 48  # distance fields kept (a task's targets; GCWorld's are 1.3 MB each, over its open cells)


def open_graph(passable: np.ndarray, cell_m: float) -> csr_matrix:
    """`services.advisors.sensed.grid_graph(passable, ones, cell_m)`, the same matrix entry for
    entry (so Dijkstra gives the same figures), built from the edges that exist only: on
    GCWorld's 0.76 M cells that is ~60 MB of scratch instead of ~150 MB."""
    h, w = passable.shape
    steps = sorted(_NEIGHBOURS)  # a row's edges in grid_graph's order
    edges = np.zeros((h, w, len(steps)), dtype=bool)
    for k, (dr, dc) in enumerate(steps):
        a = (slice(max(0, -dr), h - max(0, dr)), slice(max(0, -dc), w - max(0, dc)))
        b = (slice(max(0, dr), h - max(0, -dr)), slice(max(0, dc), w - max(0, -dc)))
        edges[a + (k,)] = passable[a] & passable[b]
    counts = edges.sum(axis=2, dtype=np.int64).ravel()
    slot = np.flatnonzero(edges)  # (cell, step) pairs, cell by cell, steps in order
    del edges
    k = (slot % len(steps)).astype(np.int8)
    cell = slot // len(steps)
    del slot
    offset = np.array([dr * w + dc for dr, dc in steps], dtype=np.int64)
    # grid_graph's weight, 0.5 * length * cell * (cost + cost), with both costs 1
    weight = np.array([(0.5 * math.hypot(dr, dc) * cell_m) * 2.0 for dr, dc in steps])
    indices = (cell + offset[k]).astype(np.int32)
    del cell
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return csr_matrix((weight[k], indices, indptr), shape=(h * w, h * w))


class Geodesics:
    def __init__(self, world: World, radius: float, within_m: float, resolution_m: float = 0.02,
                 space: BodySpace | None = None):
        """`space`: the world's body space if already at hand (`worlds.reach.load_or_make`)."""
        self.space = space if space is not None else body_space(world, radius, resolution_m)
        self.within = float(within_m)
        self.resolution = resolution_m
        self.cell = resolution_m * POOL
        self.open = self.space.pooled(POOL)
        self.graph = open_graph(self.open, self.cell) if self.open.size else None
        self._where = np.flatnonzero(self.open.ravel())  # a field holds its open cells only (the rest: inf)
        self._slot = np.full(self.open.size, -1, dtype=np.int32)  # a cell's place in a field (-1: closed)
        self._slot[self._where] = np.arange(len(self._where), dtype=np.int32)
        self._fields: dict[tuple[float, float], np.ndarray] = {}  # the newest KEEP fields, oldest first

    def reachable(self, targets: list[tuple[float, float]]) -> list[bool]:
        return reachable(self.space, targets, self.within)

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        ox, oy = self.space.origin
        return cell_index(oy, y, self.cell), cell_index(ox, x, self.cell)

    def field(self, target: tuple[float, float]) -> np.ndarray:
        """Shortest way (m) from every 10 cm cell to within the success radius of `target`."""
        h, w = self.open.shape
        dist = np.full(h * w, np.inf, dtype=np.float32)
        dist[self._where] = self._open_field(target)
        return dist.reshape(h, w)

    def _open_field(self, target: tuple[float, float]) -> np.ndarray:
        """`field` at the open cells (a closed cell has no edge, so no way from it but inf)."""
        key = (float(target[0]), float(target[1]))
        if key not in self._fields:
            h, w = self.open.shape
            m = int(math.ceil(self.within / self.cell)) + 1
            gr, gc = self._cell(*key)
            r0, r1, c0, c1 = max(0, gr - m), min(h, gr + m + 1), max(0, gc - m), min(w, gc + m + 1)
            goals = np.zeros(0, dtype=np.int64)
            if r0 < r1 and c0 < c1:
                ys, xs = np.mgrid[r0:r1, c0:c1]
                ox, oy = self.space.origin
                cx, cy = cell_centre(ox, xs, self.cell), cell_centre(oy, ys, self.cell)
                near = (np.hypot(cx - key[0], cy - key[1]) <= self.within) & self.open[r0:r1, c0:c1]
                goals = (ys * w + xs)[near]
            if len(goals) == 0 or self.graph is None:
                self._fields[key] = np.full(len(self._where), np.inf, dtype=np.float32)
            else:
                dist = dijkstra(self.graph, directed=True, indices=goals, min_only=True)
                self._fields[key] = dist[self._where].astype(np.float32)
            while len(self._fields) > KEEP:
                del self._fields[next(iter(self._fields))]
        return self._fields[key]

    def shortest(self, start: tuple[float, float], target: tuple[float, float]) -> float:
        """The shortest collision-free way from `start` to within the success radius of `target`
        (0 when it starts there; inf when there is none)."""
        if math.dist(start, target) <= self.within:
            return 0.0
        dist = self._open_field(target)
        r, c = self._cell(*start)
        h, w = self.open.shape
        best = math.inf
        for dr in (-1, 0, 1):  # the start's own cell, or the nearest open one beside it
            for dc in (-1, 0, 1):
                if 0 <= r + dr < h and 0 <= c + dc < w:
                    at = int(self._slot[(r + dr) * w + c + dc])
                    here = float(dist[at]) if at >= 0 else math.inf
                    best = min(best, here + (math.hypot(dr, dc) * self.cell if dr or dc else 0.0))
        return best


def spl_term(reached: bool, shortest_m: float, travelled_m: float) -> float:
    """One target's S * l / max(p, l) (1 for a success that had nowhere to go)."""
    if not reached:
        return 0.0
    if shortest_m <= 0.0:
        return 1.0
    return shortest_m / max(travelled_m, shortest_m)


def score_run(result: dict, geo: Geodesics) -> None:
    """Mark each target of a run's JSON reachable or not, with its shortest way and SPL term;
    add the run's success over reachable targets and its SPL (over reachable targets)."""
    per = result["per_target"]
    flags = geo.reachable([tuple(t["target"]) for t in per])
    for t, ok in zip(per, flags):
        t["reachable"] = bool(ok)
        if ok and "start" in t:
            l = geo.shortest(tuple(t["start"]), tuple(t["target"]))
            t["shortest_m"] = round(l, 3) if math.isfinite(l) else None
            t["spl"] = round(spl_term(t["reached"], l, t["distance_m"]), 4) if math.isfinite(l) else None
    n = sum(flags)
    result["targets_reachable"] = n
    result["reached_of_reachable"] = sum(t["reached"] and t["reachable"] for t in per)
    result["success_rate_reachable"] = round(result["reached_of_reachable"] / max(1, n), 4)
    # given up before the action budget although the true map says the body can get there
    result["false_give_ups"] = sum(t["reachable"] and not t["reached"] and "no way" in t.get("reason", "")
                                   for t in per)
    terms = [t["spl"] for t in per if t.get("spl") is not None]
    result["spl"] = round(float(np.mean(terms)), 4) if terms else None
    result["reach_resolution_m"] = geo.resolution
