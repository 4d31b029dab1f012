"""Scoring against the true map gives the figures its whole-grid definition gives, with less memory."""

import math

import numpy as np
from scipy.sparse.csgraph import dijkstra

from services.advisors.sensed import grid_graph
from services.experiment.spl import POOL, Geodesics, open_graph, score_run
from worlds import load_world
from worlds.reach import body_space_reference, reachable


class WholeGrid:
    """Scoring as it was: the body space from one distance transform, grid_graph, full fields."""

    def __init__(self, world, radius, within):
        self.space = body_space_reference(world, radius)
        self.within, self.cell = within, 0.02 * POOL
        self.open = self.space.pooled(POOL)
        self.graph = grid_graph(self.open, np.ones(self.open.shape), self.cell)

    def shortest(self, start, target):
        if math.dist(start, target) <= self.within:
            return 0.0
        h, w = self.open.shape
        ox, oy = self.space.origin
        ys, xs = np.mgrid[0:h, 0:w]
        near = (np.hypot(ox + (xs + 0.5) * self.cell - target[0], oy + (ys + 0.5) * self.cell - target[1])
                <= self.within) & self.open
        goals = (ys * w + xs)[near]
        if not len(goals):
            return math.inf
        dist = dijkstra(self.graph, directed=True, indices=goals, min_only=True).reshape(h, w).astype(np.float32)
        r, c = int(math.floor((start[1] - oy) / self.cell)), int(math.floor((start[0] - ox) / self.cell))
        best = math.inf
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if 0 <= r + dr < h and 0 <= c + dc < w:
                    best = min(best, float(dist[r + dr, c + dc]) + (math.hypot(dr, dc) * self.cell if dr or dc else 0.0))
        return best


def test_the_graph_of_open_cells_is_grid_graph_entry_for_entry():
    rng = np.random.default_rng(4)
    passable = rng.random((23, 31)) < 0.7
    lean, full = open_graph(passable, 0.1), grid_graph(passable, np.ones(passable.shape), 0.1)
    assert np.array_equal(lean.indptr, full.indptr) and np.array_equal(lean.indices, full.indices)
    assert np.array_equal(lean.data, full.data) and lean.nnz > 1000


def test_shortest_ways_and_reachability_in_the_small_office_are_those_of_the_whole_grid():
    world = load_world("small-office", 0.4)
    geo, whole = Geodesics(world, 0.4, 1.0), WholeGrid(world, 0.4, 1.0)
    x0, y0, x1, y1 = world.bounds
    rng = np.random.default_rng(7)
    points = [(float(x), float(y)) for x, y in zip(rng.uniform(x0 - 1, x1 + 1, 60), rng.uniform(y0 - 1, y1 + 1, 60))]
    assert geo.reachable(points) == reachable(whole.space, points, 1.0)
    assert 10 < sum(geo.reachable(points)) < len(points)  # some in reach, some walled off or outside
    ways = [(geo.shortest(a, b), whole.shortest(a, b)) for a, b in zip(points[:30], points[30:])]
    assert all(new == old or (math.isinf(new) and math.isinf(old)) for new, old in ways), ways
    assert sum(math.isfinite(new) and new > 0 for new, _ in ways) >= 5


def test_a_scored_run_in_the_small_office_has_the_figures_of_the_whole_grid():
    world = load_world("small-office", 0.4)
    geo, whole = Geodesics(world, 0.4, 1.0), WholeGrid(world, 0.4, 1.0)
    x0, y0, x1, y1 = world.bounds
    rng = np.random.default_rng(3)
    per = [{"target": [float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))],
            "start": [float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))],
            "reached": bool(rng.random() < 0.6), "distance_m": float(rng.uniform(1, 40))} for _ in range(12)]
    run = {"per_target": [dict(t) for t in per]}
    score_run(run, geo)
    for t, mine in zip(per, run["per_target"]):
        if not mine["reachable"]:
            continue
        l = whole.shortest(tuple(t["start"]), tuple(t["target"]))
        assert mine["shortest_m"] == (round(l, 3) if math.isfinite(l) else None)
