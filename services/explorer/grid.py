"""The passage grid, occupancy mapping and the passage network (III-B, III-C).

The passage grid lays 1 m x 1 m cells over the world's footprint. A cell is unlabelled (0),
obstructed (-1) or part of passage k (k >= 1).

Occupancy mapping: within one view, a beam that ends inside a cell is a *hit* for it; a beam
that crosses a cell and ends beyond it is a *pass*. A cell is unobstructed in that view when
hits / (hits + passes) <= 0.5. `occupancy_counts` is the vectorised kernel;
`occupancy_counts_reference` walks each beam exactly (Amanatides-Woo) and is what tests hold it to.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

from shared.geometry import cell_centre, cell_index

UNLABELLED = 0
OBSTRUCTED = -1


class PassageGrid:
    def __init__(self, bounds: tuple[float, float, float, float], cell_m: float = 1.0):
        self.x0, self.y0 = float(bounds[0]), float(bounds[1])
        self.cell = float(cell_m)
        self.nx = max(1, int(math.ceil((bounds[2] - bounds[0]) / cell_m)))
        self.ny = max(1, int(math.ceil((bounds[3] - bounds[1]) / cell_m)))
        self.labels = np.zeros((self.nx, self.ny), dtype=np.int32)  # indexed [i, j] = [x, y]

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        return cell_index(self.x0, x, self.cell), cell_index(self.y0, y, self.cell)

    def inside(self, c: tuple[int, int]) -> bool:
        return 0 <= c[0] < self.nx and 0 <= c[1] < self.ny

    def centre(self, c: tuple[int, int]) -> tuple[float, float]:
        return cell_centre(self.x0, c[0], self.cell), cell_centre(self.y0, c[1], self.cell)

    def centres(self, cells: np.ndarray) -> np.ndarray:
        """(N, 2) x, y of the centres of cells given as rows (i, j, ...), as `passage_cells` and
        `obstructed_cells` give them (none: (0, 2))."""
        cells = np.asarray(cells)
        return np.stack([cell_centre(self.x0, cells[:, 0], self.cell), cell_centre(self.y0, cells[:, 1], self.cell)], 1)

    def label(self, c: tuple[int, int]) -> int:
        return int(self.labels[c]) if self.inside(c) else OBSTRUCTED

    def label_at(self, x: float, y: float) -> int:
        return self.label(self.cell_of(x, y))

    def passage_cells(self) -> np.ndarray:
        """(N, 3): i, j, passage number of every cell labelled with a passage."""
        i, j = np.nonzero(self.labels > 0)
        return np.stack([i, j, self.labels[i, j]], axis=1)

    def obstructed_cells(self) -> np.ndarray:
        i, j = np.nonzero(self.labels == OBSTRUCTED)
        return np.stack([i, j], axis=1)


def occupancy_counts(x: float, y: float, theta: float, ranges: np.ndarray, angles: np.ndarray,
                     range_max: float, grid: PassageGrid, within_m: float
                     ) -> dict[tuple[int, int], tuple[int, int]]:
    """Hits and passes per cell for one view, over the cells beams enter within `within_m`.

    Vectorised exact grid traversal: each beam's crossings of the vertical and horizontal cell
    borders are sorted, and the midpoint of each piece between crossings names the cell it lies
    in. A beam counts once per cell it enters: a hit for the cell holding its end point (if it
    returned), a pass for every other. Returns {cell: (hits, passes)}.
    """
    r = np.asarray(ranges, dtype=np.float64)
    a = theta + np.asarray(angles, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    reach = np.minimum(r, within_m + 1.5 * grid.cell)  # far enough to find the cell a beam ends in
    m = int(math.ceil((within_m + 1.5 * grid.cell) / grid.cell)) + 1

    def crossings(origin: float, base: float, d: np.ndarray) -> np.ndarray:
        k0 = np.floor((origin - base) / grid.cell)
        ks = np.arange(1, m + 1)[None, :]
        border = np.where(d[:, None] > 0, k0 + ks, k0 - ks + 1) * grid.cell + base
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (border - origin) / d[:, None]
        t[~np.isfinite(t) | (t <= 0)] = np.inf
        return t

    t = np.concatenate([np.zeros((len(r), 1)), crossings(x, grid.x0, c), crossings(y, grid.y0, s),
                        reach[:, None]], axis=1)
    t[t > reach[:, None]] = np.inf
    t.sort(axis=1)
    t0, t1 = t[:, :-1], t[:, 1:]
    piece = np.isfinite(t1) & (t1 > t0 + 1e-12) & (t0 < within_m)
    mid = 0.5 * (t0 + t1)
    beam = np.broadcast_to(np.arange(len(r))[:, None], mid.shape)[piece]
    mid = mid[piece]
    ci = cell_index(grid.x0, x + mid * c[beam], grid.cell)
    cj = cell_index(grid.y0, y + mid * s[beam], grid.cell)
    returned = r[beam] < range_max
    end_i = cell_index(grid.x0, x + r[beam] * c[beam], grid.cell)
    end_j = cell_index(grid.y0, y + r[beam] * s[beam], grid.cell)
    hit = returned & (ci == end_i) & (cj == end_j)
    key = (ci + 1) * (grid.ny + 3) + (cj + 1)
    uniq, inv = np.unique(key, return_inverse=True)
    hits = np.bincount(inv, weights=hit, minlength=len(uniq)).astype(np.int64)
    total = np.bincount(inv, minlength=len(uniq))
    return {(int(u // (grid.ny + 3)) - 1, int(u % (grid.ny + 3)) - 1): (int(h), int(n - h))
            for u, h, n in zip(uniq, hits, total)}


def _cells_on_ray(x: float, y: float, dx: float, dy: float, length: float, grid: PassageGrid):
    """(cell, distance at which the ray enters it) for every cell a ray of `length` crosses."""
    i, j = grid.cell_of(x, y)
    cells = [((i, j), 0.0)]
    step_i, step_j = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    next_x = grid.x0 + (i + (step_i > 0)) * grid.cell
    next_y = grid.y0 + (j + (step_j > 0)) * grid.cell
    t_x = (next_x - x) / dx if dx != 0 else math.inf
    t_y = (next_y - y) / dy if dy != 0 else math.inf
    dt_x = grid.cell / abs(dx) if dx != 0 else math.inf
    dt_y = grid.cell / abs(dy) if dy != 0 else math.inf
    while min(t_x, t_y) < length:
        if t_x < t_y:
            i += step_i
            entered, t_x = t_x, t_x + dt_x
        else:
            j += step_j
            entered, t_y = t_y, t_y + dt_y
        cells.append(((i, j), entered))
    return cells


def occupancy_counts_reference(x: float, y: float, theta: float, ranges: np.ndarray, angles: np.ndarray,
                               range_max: float, grid: PassageGrid, within_m: float
                               ) -> dict[tuple[int, int], tuple[int, int]]:
    """Slow reference: one beam at a time, cell by cell (Amanatides-Woo)."""
    out: dict[tuple[int, int], list[int]] = {}
    for rng_, ang in zip(np.asarray(ranges, dtype=np.float64), angles):
        a = theta + float(ang)
        dx, dy = math.cos(a), math.sin(a)
        end = grid.cell_of(x + rng_ * dx, y + rng_ * dy) if rng_ < range_max else None
        for cell, entered in _cells_on_ray(x, y, dx, dy, float(rng_), grid):
            if entered >= within_m:
                break
            h_p = out.setdefault(cell, [0, 0])
            h_p[0 if cell == end else 1] += 1
    return {k: (v[0], v[1]) for k, v in out.items()}


def unobstructed(counts: tuple[int, int], ratio: float = 0.5) -> bool:
    hits, passes = counts
    return hits + passes > 0 and hits / (hits + passes) <= ratio


class PassageNetwork:
    """A vertex per labelled passage cell; an edge when the robot travelled between the two cells,
    or a view labelled an adjacent cell unobstructed (III-C)."""

    def __init__(self):
        self.graph = nx.Graph()
        self.setbacks = 0  # how many times a trip along the network failed and charged its edges

    def charge(self, edges, cost: float) -> None:
        """A trip stopped getting anywhere along these edges: each costs `cost` cells more from
        now on (ours), so the next path goes round where the body could not pass if any way round
        is not much longer, and comes back only if none is. Charges add up."""
        for u, v in edges:
            if self.graph.has_edge(u, v):
                self.graph.edges[u, v]["cost"] = self.graph.edges[u, v].get("cost", 1.0) + cost
                self.setbacks += 1

    def add_cell(self, c: tuple[int, int]) -> None:
        self.graph.add_node(c)

    def connect(self, a: tuple[int, int], b: tuple[int, int]) -> None:
        if a != b:
            self.graph.add_edge(a, b)

    def hops_from(self, a: tuple[int, int]) -> dict[tuple[int, int], int]:
        """Breadth-first distances (in cells) from a to every cell it connects to."""
        return dict(nx.single_source_shortest_path_length(self.graph, a)) if a in self.graph else {}

    def component(self, a: tuple[int, int]) -> set[tuple[int, int]]:
        return set(nx.node_connected_component(self.graph, a)) if a in self.graph else set()

    def path(self, a: tuple[int, int], b: tuple[int, int]) -> list[tuple[int, int]] | None:
        """Breadth-first search: the fewest cells from a to b (III-C: the network's heuristic
        formation supports no admissible A* estimate). Once an edge has been charged (`charge`),
        the cheapest path instead: every other edge costs one cell."""
        if a not in self.graph or b not in self.graph:
            return None
        try:
            if self.setbacks:
                return nx.shortest_path(self.graph, a, b, weight="cost")  # Dijkstra; a missing cost is 1
            return nx.shortest_path(self.graph, a, b)  # unweighted: BFS
        except nx.NetworkXNoPath:
            return None
