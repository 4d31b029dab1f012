"""Scoring an exploration against the true map (never seen by the robot).

- coverage: the fraction of the world's free 1 m cells covered by the model, V's measure: a
  cell counts when any part of it lies inside a region of the skeleton (`coverage_cell_centres`
  counts only cells whose centre does; the paper does not say which it used);
- hallway_coverage: the fraction of the main hallways' length captured by passages. Each
  ground-truth hallway rectangle at least d long (alcoves are not hallways) is cut across its
  axis into 0.5 m slices; a slice is captured when a passage cell overlaps it. Measured along
  the hallway rather than cell by cell because a 1 m grid is not aligned with the walls: cells
  a wall runs through are obstructed by III-B's own rule, which caps cell counts near 60% in a
  2.4 m hallway however well it is explored. The cell-by-cell figure is reported too
  (hallway_cells_coverage);
- rooms_entered: how many ground-truth rooms the robot's centre went into.
"""

from __future__ import annotations

import numpy as np

from shared.geometry import cell_centre, cell_index
from worlds.model import World
from worlds.raster import reachable_free

from .grid import PassageGrid
from .skeleton import Skeleton


def free_cells(world: World, grid: PassageGrid) -> np.ndarray:
    """Boolean [i, j] grid: cells at least half of whose area is free space reachable from the start."""
    fine = 0.1
    free, (ox, oy) = reachable_free(world, fine)
    ys, xs = np.nonzero(free)
    cx = cell_index(grid.x0, cell_centre(ox, xs, fine), grid.cell)
    cy = cell_index(grid.y0, cell_centre(oy, ys, fine), grid.cell)
    ok = (cx >= 0) & (cx < grid.nx) & (cy >= 0) & (cy < grid.ny)
    counts = np.zeros((grid.nx, grid.ny))
    np.add.at(counts, (cx[ok], cy[ok]), 1)
    return counts >= 0.5 * (grid.cell / fine) ** 2


def cell_centres(grid: PassageGrid) -> tuple[np.ndarray, np.ndarray]:
    i, j = np.meshgrid(np.arange(grid.nx), np.arange(grid.ny), indexing="ij")
    return cell_centre(grid.x0, i, grid.cell), cell_centre(grid.y0, j, grid.cell)


def model_cells(skeleton: Skeleton, grid: PassageGrid, centres_only: bool = False) -> np.ndarray:
    """Cells the skeleton covers: any part of the cell inside a region (or, with `centres_only`,
    the cell's centre). The paper does not say which; both are reported. Each region is tested
    on the cells of its bounding box (and one cell more) only: the same test on the same floats
    as `model_cells_reference`, which tests every cell (a GCWorld skeleton's 400 regions: 21 ->
    ~2 ms)."""
    h = 0.0 if centres_only else grid.cell / 2
    cx = cell_centre(grid.x0, np.arange(grid.nx), grid.cell)[:, None]
    cy = cell_centre(grid.y0, np.arange(grid.ny), grid.cell)[None, :]
    covered = np.zeros((grid.nx, grid.ny), dtype=bool)
    for r in skeleton.regions:
        reach = r.radius + h + grid.cell  # a cell whose centre is farther along an axis cannot touch
        i0 = max(0, int(np.floor((r.x - reach - grid.x0) / grid.cell)))
        i1 = min(grid.nx, int(np.ceil((r.x + reach - grid.x0) / grid.cell)) + 1)
        j0 = max(0, int(np.floor((r.y - reach - grid.y0) / grid.cell)))
        j1 = min(grid.ny, int(np.ceil((r.y + reach - grid.y0) / grid.cell)) + 1)
        if i0 >= i1 or j0 >= j1:
            continue
        # nearest point of each cell to the region's centre
        nx_ = np.clip(r.x, cx[i0:i1] - h, cx[i0:i1] + h)
        ny_ = np.clip(r.y, cy[:, j0:j1] - h, cy[:, j0:j1] + h)
        covered[i0:i1, j0:j1] |= (nx_ - r.x) ** 2 + (ny_ - r.y) ** 2 < r.radius ** 2
    return covered


def model_cells_reference(skeleton: Skeleton, grid: PassageGrid, centres_only: bool = False) -> np.ndarray:
    """`model_cells`' definition: every region against every cell."""
    cx, cy = cell_centres(grid)
    h = 0.0 if centres_only else grid.cell / 2
    covered = np.zeros((grid.nx, grid.ny), dtype=bool)
    for r in skeleton.regions:
        nx_ = np.clip(r.x, cx - h, cx + h)
        ny_ = np.clip(r.y, cy - h, cy + h)
        covered |= (nx_ - r.x) ** 2 + (ny_ - r.y) ** 2 < r.radius ** 2
    return covered


def truth_cells(areas, grid: PassageGrid, kind: str, names: set[str] | None = None) -> np.ndarray:
    """Cells whose centre lies in a ground-truth area of this kind (optionally only the named ones)."""
    cx, cy = cell_centres(grid)
    out = np.zeros((grid.nx, grid.ny), dtype=bool)
    for a in areas:
        if a.kind == kind and (names is None or a.name in names):
            out |= a.contains(cx, cy)
    return out


def _cells_overlapping(grid: PassageGrid, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    eps = 1e-9
    i0, i1 = cell_index(grid.x0, x0, grid.cell), int(np.floor((x1 - grid.x0 - eps) / grid.cell))
    j0, j1 = cell_index(grid.y0, y0, grid.cell), int(np.floor((y1 - grid.y0 - eps) / grid.cell))
    i0, j0 = max(i0, 0), max(j0, 0)
    return grid.labels[i0:max(i0, i1 + 1), j0:max(j0, j1 + 1)]


def hallway_length_coverage(areas, grid: PassageGrid, min_length_m: float, slice_m: float = 0.5
                            ) -> tuple[float | None, dict[str, float]]:
    """(captured fraction of all main hallways' length, per hallway name)."""
    per: dict[str, list[int]] = {}
    for a in areas:
        if a.kind != "hallway":
            continue
        x0, y0, x1, y1 = a.rect
        along_x = (x1 - x0) >= (y1 - y0)
        length = (x1 - x0) if along_x else (y1 - y0)
        if length < min_length_m:
            continue
        n = max(1, int(length // slice_m))
        tally = per.setdefault(a.name or f"hallway-{len(per)}", [0, 0])
        for k in range(n):
            lo = (x0 if along_x else y0) + k * length / n
            hi = lo + length / n
            sl = _cells_overlapping(grid, lo, y0, hi, y1) if along_x else _cells_overlapping(grid, x0, lo, x1, hi)
            tally[0] += int((sl > 0).any())
            tally[1] += 1
    if not per:
        return None, {}
    total = sum(t[1] for t in per.values())
    return sum(t[0] for t in per.values()) / total, {k: t[0] / t[1] for k, t in per.items()}


def score(world: World, grid: PassageGrid, skeleton: Skeleton, path: np.ndarray, min_hallway_m: float = 7.0,
          areas=None) -> dict:
    """Scores against the world's ground truth, or against `areas` (e.g. hand labels of a real floor)."""
    areas = world.areas if areas is None else areas
    free = free_cells(world, grid)
    covered = model_cells(skeleton, grid) & free
    centres = model_cells(skeleton, grid, centres_only=True) & free
    result = {"coverage": float(covered.sum() / max(1, free.sum())),
              "coverage_cell_centres": float(centres.sum() / max(1, free.sum())),
              "passage_cells_fraction": float(((grid.labels > 0) & free).sum() / max(1, free.sum())),
              "free_cells": int(free.sum())}
    overall, per = hallway_length_coverage(areas, grid, min_hallway_m)
    result["hallway_coverage"] = overall
    result["hallway_coverage_per_hallway"] = {k: round(v, 4) for k, v in per.items()}
    halls = truth_cells(areas, grid, "hallway") & free
    result["hallway_cells_coverage"] = float((halls & (grid.labels > 0)).sum() / halls.sum()) if halls.any() else None
    rooms = [a for a in areas if a.kind == "room"]
    if rooms:
        p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        entered = {a.name or str(k) for k, a in enumerate(rooms) if a.contains(p[:, 0], p[:, 1]).any()}
        result["rooms_entered"] = len(entered)
    else:
        result["rooms_entered"] = None
    return result
