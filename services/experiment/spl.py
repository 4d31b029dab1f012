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
from scipy.sparse.csgraph import dijkstra

from services.advisors.sensed import grid_graph
from shared.geometry import cell_centre, cell_index
from worlds.model import World
from worlds.reach import body_space, reachable

POOL = 5  # 2 cm cells per 10 cm cell
KEEP = 48  # distance fields kept (a task's targets; GCWorld's are 3 MB each)


class Geodesics:
    def __init__(self, world: World, radius: float, within_m: float, resolution_m: float = 0.02):
        self.space = body_space(world, radius, resolution_m)
        self.within = float(within_m)
        self.resolution = resolution_m
        self.cell = resolution_m * POOL
        self.open = self.space.pooled(POOL)
        self.graph = grid_graph(self.open, np.ones(self.open.shape), self.cell) if self.open.size else None
        self._fields: dict[tuple[float, float], np.ndarray] = {}  # the newest KEEP fields, oldest first

    def reachable(self, targets: list[tuple[float, float]]) -> list[bool]:
        return reachable(self.space, targets, self.within)

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        ox, oy = self.space.origin
        return cell_index(oy, y, self.cell), cell_index(ox, x, self.cell)

    def field(self, target: tuple[float, float]) -> np.ndarray:
        """Shortest way (m) from every 10 cm cell to within the success radius of `target`."""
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
                dist = np.full((h, w), np.inf, dtype=np.float32)
            else:
                dist = dijkstra(self.graph, directed=True, indices=goals, min_only=True).reshape(h, w).astype(np.float32)
            self._fields[key] = dist
            while len(self._fields) > KEEP:
                del self._fields[next(iter(self._fields))]
        return self._fields[key]

    def shortest(self, start: tuple[float, float], target: tuple[float, float]) -> float:
        """The shortest collision-free way from `start` to within the success radius of `target`
        (0 when it starts there; inf when there is none)."""
        if math.dist(start, target) <= self.within:
            return 0.0
        dist = self.field(target)
        r, c = self._cell(*start)
        h, w = dist.shape
        best = math.inf
        for dr in (-1, 0, 1):  # the start's own cell, or the nearest open one beside it
            for dc in (-1, 0, 1):
                if 0 <= r + dr < h and 0 <= c + dc < w:
                    best = min(best, float(dist[r + dr, c + dc]) + (math.hypot(dr, dc) * self.cell if dr or dc else 0.0))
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
