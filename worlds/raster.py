"""Grid views of a world: walls rasterised onto cells, the free space reachable from the start.

These are reference computations over the true map (world info, start checks, later the
planner's grid baseline and reachability); the robot itself never sees them.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .model import World


def wall_samples(segments: np.ndarray, step: float) -> np.ndarray:
    """(N, 2) points along every wall segment, both ends included, at most `step` apart."""
    seg = segments
    length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
    n = np.maximum(2, np.ceil(length / step).astype(np.int64) + 1)
    idx = np.repeat(np.arange(len(seg)), n)
    offsets = np.concatenate([[0], np.cumsum(n)[:-1]])
    t = (np.arange(idx.size) - offsets[idx]) / (n[idx] - 1)
    return np.stack([seg[idx, 0] + t * (seg[idx, 2] - seg[idx, 0]), seg[idx, 1] + t * (seg[idx, 3] - seg[idx, 1])], 1)


def wall_cells(world: World, resolution: float) -> tuple[np.ndarray, tuple[float, float]]:
    """Boolean grid (rows = y, cols = x) of cells any wall segment passes through.

    Each segment is sampled at a quarter of the resolution, so no cell it crosses is missed by
    more than a sliver. Returns the grid and its origin (x, y) of cell (0, 0)'s corner.
    """
    xmin, ymin, xmax, ymax = world.bounds
    nx = int(np.ceil((xmax - xmin) / resolution)) + 1
    ny = int(np.ceil((ymax - ymin) / resolution)) + 1
    grid = np.zeros((ny, nx), dtype=bool)
    x, y = wall_samples(world.segments, resolution / 4).T
    cx = np.clip(((x - xmin) / resolution).astype(np.int64), 0, nx - 1)
    cy = np.clip(((y - ymin) / resolution).astype(np.int64), 0, ny - 1)
    grid[cy, cx] = True
    return grid, (xmin, ymin)


def reachable_free(world: World, resolution: float = 0.1) -> tuple[np.ndarray, tuple[float, float]]:
    """Cells connected to the start cell without crossing a wall cell (4-connectivity)."""
    walls, origin = wall_cells(world, resolution)
    labels, _ = ndimage.label(~walls)
    cx = int((world.start.x - origin[0]) / resolution)
    cy = int((world.start.y - origin[1]) / resolution)
    if not (0 <= cy < walls.shape[0] and 0 <= cx < walls.shape[1]) or labels[cy, cx] == 0:
        return np.zeros_like(walls), origin
    free = labels == labels[cy, cx]
    # A start outside every enclosure floods out to the bounding box: that is not a floor.
    return free, origin


def leaks(world: World, resolution: float = 0.1) -> bool:
    """Whether the free space around the start is not a floor: there is none, or it reaches the
    edge of the footprint (the walls do not enclose the start)."""
    free, _ = reachable_free(world, resolution)
    return not free.any() or free[0].any() or free[-1].any() or free[:, 0].any() or free[:, -1].any()


def free_area_m2(world: World, resolution: float = 0.1) -> float:
    free, _ = reachable_free(world, resolution)
    return float(free.sum()) * resolution * resolution


def clearance(world: World, x: float, y: float) -> float:
    """Exact distance from a point to the nearest wall segment, metres."""
    seg = world.segments
    ax, ay = seg[:, 0], seg[:, 1]
    dx, dy = seg[:, 2] - ax, seg[:, 3] - ay
    l2 = dx * dx + dy * dy
    t = np.clip(((x - ax) * dx + (y - ay) * dy) / np.where(l2 > 0, l2, 1.0), 0.0, 1.0)
    return float(np.min(np.hypot(ax + t * dx - x, ay + t * dy - y)))
