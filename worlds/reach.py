"""Which targets a round body can reach at all, on the true map (the physical ceiling of a task).

The walls are rasterised at `resolution` (2 cm by default) and each free cell's clearance is
estimated with a Euclidean distance transform; cells whose estimate lies within a cell of the
body's radius (GCWorld's doorways leave the body a few centimetres) get their exact clearance
from walls sampled every 5 mm. Cells whose centre clears the radius and connect to the start's
(8-connectivity) are where the body's centre can go. A target is reachable when such a centre
lies within `within_m` of it (the reach rule: 1 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from shared.geometry import cell_centre

from .model import World
from .raster import wall_cells


@dataclass
class BodySpace:
    centres: np.ndarray  # (N, 2) x, y of every cell the body's centre can reach from the start
    tree: cKDTree
    mask: np.ndarray | None = None  # those cells as a grid (row = y), at `resolution` from `origin`
    origin: tuple[float, float] = (0.0, 0.0)
    resolution: float = 0.02

    def pooled(self, factor: int) -> np.ndarray:
        """The mask on cells `factor` times larger: a coarse cell is open when any fine cell in it
        is. The body's centre space on either side of a wall lies at least a body's width apart,
        so pooling keeps every doorway open and opens no wall."""
        if self.mask is None:
            return np.zeros((0, 0), dtype=bool)
        h, w = self.mask.shape
        H, W = -(-h // factor), -(-w // factor)
        padded = np.zeros((H * factor, W * factor), dtype=bool)
        padded[:h, :w] = self.mask
        return padded.reshape(H, factor, W, factor).any(axis=(1, 3))


def _wall_samples(world: World, step: float) -> np.ndarray:
    seg = world.segments
    length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
    n = np.maximum(2, np.ceil(length / step).astype(np.int64) + 1)
    idx = np.repeat(np.arange(len(seg)), n)
    t = (np.arange(idx.size) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n - 1, n)
    return np.stack([seg[idx, 0] + t * (seg[idx, 2] - seg[idx, 0]), seg[idx, 1] + t * (seg[idx, 3] - seg[idx, 1])], 1)


def body_space(world: World, radius: float, resolution: float = 0.02) -> BodySpace:
    walls, (ox, oy) = wall_cells(world, resolution)
    clear = ndimage.distance_transform_edt(~walls) * resolution
    ok = clear >= radius + resolution
    border = ~ok & (clear >= radius - resolution)
    rows, cols = np.nonzero(border)
    if rows.size:
        pts = np.stack([cell_centre(ox, cols, resolution), cell_centre(oy, rows, resolution)], 1)
        exact, _ = cKDTree(_wall_samples(world, 0.005)).query(pts)
        ok[rows, cols] = exact >= radius
    labels, _ = ndimage.label(ok, structure=np.ones((3, 3), dtype=bool))
    r, c = int((world.start.y - oy) / resolution), int((world.start.x - ox) / resolution)
    if not (0 <= r < ok.shape[0] and 0 <= c < ok.shape[1]) or labels[r, c] == 0:
        centres, mask = np.zeros((0, 2)), np.zeros_like(ok)
    else:
        mask = labels == labels[r, c]
        ys, xs = np.nonzero(mask)
        centres = np.stack([cell_centre(ox, xs, resolution), cell_centre(oy, ys, resolution)], 1)
    return BodySpace(centres, cKDTree(centres) if len(centres) else None, mask, (float(ox), float(oy)), resolution)


def reachable(space: BodySpace, targets: list[tuple[float, float]], within_m: float = 1.0) -> list[bool]:
    """Each target: can the body's centre get within `within_m` of it?"""
    if space.tree is None:
        return [False] * len(targets)
    d, _ = space.tree.query(np.asarray(targets, dtype=np.float64).reshape(-1, 2))
    return [bool(v <= within_m) for v in np.atleast_1d(d)]
