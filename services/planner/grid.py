"""The metric-map baseline (IV): A* on the true occupancy grid, as SemaFORR's earlier work did.

Cells at `resolution` are free when their centre is at least the body's radius from every wall
(a distance transform of the rasterised walls), restricted to the free space reachable from the
world's start; moves go to the 8 neighbours. This planner reads the true map, which the robot
never has: it is here to compare graph sizes and planning times with the skeleton's.
"""

from __future__ import annotations

import heapq
import math

from scipy import ndimage

from shared.geometry import cell_centre
from worlds.model import World
from worlds.raster import reachable_free, wall_cells

_MOVES = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


class GridPlanner:
    def __init__(self, world: World, radius: float, resolution: float = 0.2):
        self.res = resolution
        walls, self.origin = wall_cells(world, resolution)
        clearance = ndimage.distance_transform_edt(~walls) * resolution
        reach, _ = reachable_free(world, resolution)
        self.free = (clearance >= radius) & reach  # rows = y, cols = x
        ny, nx_ = self.free.shape
        f = self.free
        # undirected 8-neighbour pairs between free cells
        pairs = (f[:, 1:] & f[:, :-1]).sum() + (f[1:, :] & f[:-1, :]).sum() \
            + (f[1:, 1:] & f[:-1, :-1]).sum() + (f[1:, :-1] & f[:-1, 1:]).sum()
        self.vertices, self.edges = int(f.sum()), int(pairs)

    def cell(self, p: tuple[float, float]) -> tuple[int, int]:
        return int((p[1] - self.origin[1]) / self.res), int((p[0] - self.origin[0]) / self.res)

    def centre(self, c: tuple[int, int]) -> tuple[float, float]:
        return cell_centre(self.origin[0], c[1], self.res), cell_centre(self.origin[1], c[0], self.res)

    def _nearest_free(self, c: tuple[int, int], reach: int = 10) -> tuple[int, int] | None:
        ny, nx_ = self.free.shape
        best = None
        for dr in range(-reach, reach + 1):
            for dc in range(-reach, reach + 1):
                r, k = c[0] + dr, c[1] + dc
                if 0 <= r < ny and 0 <= k < nx_ and self.free[r, k]:
                    d = dr * dr + dc * dc
                    if best is None or d < best[0]:
                        best = (d, (r, k))
        return best[1] if best else None

    def plan(self, start: tuple[float, float], target: tuple[float, float]) -> list[tuple[float, float]] | None:
        s, t = self._nearest_free(self.cell(start)), self._nearest_free(self.cell(target))
        if s is None or t is None:
            return None
        free = self.free
        ny, nx_ = free.shape
        g = {s: 0.0}
        parent = {s: None}
        sqrt2 = math.sqrt(2.0)

        def h(c):  # octile distance: exact on an empty 8-connected grid
            dr, dc = abs(c[0] - t[0]), abs(c[1] - t[1])
            return (dr + dc) + (sqrt2 - 2) * min(dr, dc)

        heap = [(h(s), 0.0, s)]
        closed = set()
        while heap:
            _, cost, c = heapq.heappop(heap)
            if c in closed:
                continue
            if c == t:
                out = []
                while c is not None:
                    out.append(self.centre(c))
                    c = parent[c]
                return out[::-1]
            closed.add(c)
            r0, k0 = c
            for dr, dc in _MOVES:
                r, k = r0 + dr, k0 + dc
                if 0 <= r < ny and 0 <= k < nx_ and free[r, k] and (r, k) not in closed:
                    step = sqrt2 if dr and dc else 1.0
                    new = cost + step
                    if new < g.get((r, k), math.inf):
                        g[(r, k)] = new
                        parent[(r, k)] = c
                        heapq.heappush(heap, (new + h((r, k)), new, (r, k)))
        return None
