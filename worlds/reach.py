"""Which targets a round body can reach at all, on the true map (the physical ceiling of a task).

The walls are rasterised at `resolution` (2 cm by default) and each free cell's clearance is
estimated with a Euclidean distance transform; cells whose estimate lies within a cell of the
body's radius (GCWorld's doorways leave the body a few centimetres) get their exact clearance
from walls sampled every 5 mm. Cells whose centre clears the radius and connect to the start's
(8-connectivity) are where the body's centre can go. A target is reachable when such a centre
lies within `within_m` of it (the reach rule: 1 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from shared.geometry import cell_centre, cell_index

from .model import World
from .raster import wall_cells, wall_samples


@dataclass
class BodySpace:
    """The cells (row = y, col = x, at `resolution` from `origin`) whose centre the body's centre
    can reach from the start."""

    mask: np.ndarray
    origin: tuple[float, float] = (0.0, 0.0)
    resolution: float = 0.02

    def at(self, x: float, y: float) -> bool:
        """Whether the cell holding (x, y) is one the body's centre reaches."""
        ox, oy = self.origin
        i, j = cell_index(ox, x, self.resolution), cell_index(oy, y, self.resolution)
        return 0 <= j < self.mask.shape[0] and 0 <= i < self.mask.shape[1] and bool(self.mask[j, i])

    def near(self, x: float, y: float, within_m: float) -> bool:
        """Whether the centre of a cell the body's centre reaches lies within `within_m` of (x, y)."""
        ox, oy = self.origin
        m = int(math.ceil(within_m / self.resolution)) + 1
        i, j = cell_index(ox, x, self.resolution), cell_index(oy, y, self.resolution)
        rows, cols = self.mask[max(0, j - m):max(0, j + m + 1), max(0, i - m):max(0, i + m + 1)].nonzero()
        dx = cell_centre(ox, cols + max(0, i - m), self.resolution) - x
        dy = cell_centre(oy, rows + max(0, j - m), self.resolution) - y
        return bool((np.sqrt(dx * dx + dy * dy) <= within_m).any())

    def pooled(self, factor: int) -> np.ndarray:
        """The mask on cells `factor` times larger: a coarse cell is open when any fine cell in it
        is. The body's centre space on either side of a wall lies at least a body's width apart,
        so pooling keeps every doorway open and opens no wall."""
        h, w = self.mask.shape
        H, W = -(-h // factor), -(-w // factor)
        padded = np.zeros((H * factor, W * factor), dtype=bool)
        padded[:h, :w] = self.mask
        return padded.reshape(H, factor, W, factor).any(axis=(1, 3))


def body_space(world: World, radius: float, resolution: float = 0.02) -> BodySpace:
    walls, (ox, oy) = wall_cells(world, resolution)
    clear = ndimage.distance_transform_edt(~walls) * resolution
    ok = clear >= radius + resolution
    border = ~ok & (clear >= radius - resolution)
    rows, cols = np.nonzero(border)
    if rows.size:
        pts = np.stack([cell_centre(ox, cols, resolution), cell_centre(oy, rows, resolution)], 1)
        exact, _ = cKDTree(wall_samples(world.segments, 0.005)).query(pts)
        ok[rows, cols] = exact >= radius
    labels, _ = ndimage.label(ok, structure=np.ones((3, 3), dtype=bool))
    r, c = int((world.start.y - oy) / resolution), int((world.start.x - ox) / resolution)
    if not (0 <= r < ok.shape[0] and 0 <= c < ok.shape[1]) or labels[r, c] == 0:
        mask = np.zeros_like(ok)
    else:
        mask = labels == labels[r, c]
    return BodySpace(mask, (float(ox), float(oy)), resolution)


def reachable(space: BodySpace, targets: list[tuple[float, float]], within_m: float = 1.0) -> list[bool]:
    """Each target: can the body's centre get within `within_m` of it?"""
    return [space.near(float(x), float(y), within_m) for x, y in np.asarray(targets, dtype=np.float64).reshape(-1, 2)]
