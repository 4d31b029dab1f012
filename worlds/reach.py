"""Which targets a round body can reach at all, on the true map (the physical ceiling of a task).

The walls are rasterised at `resolution` (2 cm by default) and each free cell's clearance is
estimated with a Euclidean distance transform; cells whose estimate lies within a cell of the
body's radius (GCWorld's doorways leave the body a few centimetres) get their exact clearance
from walls sampled every 5 mm. Cells whose centre clears the radius and connect to the start's
(8-connectivity) are where the body's centre can go. A target is reachable when such a centre
lies within `within_m` of it (the reach rule: 1 m).
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path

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


TILE = 512  # cells a side of one tile of the distance transform (10 m at 2 cm)


def _clear_cells(walls: np.ndarray, radius: float, resolution: float, tile: int = TILE):
    """`ok` (the cells whose estimated clearance is at least a cell more than `radius`) and the
    border cells (within a cell of it either way), from a Euclidean distance transform computed
    tile by tile. Each tile's transform sees the walls within `halo` cells around it, more than
    the widest clearance either test looks at, so every clearance it decides on is the one the
    whole grid gives; a cell with no wall that near clears the radius either way. A whole-grid
    transform of GCWorld at 2 cm holds ~600 MB of scratch arrays (`body_space_reference`)."""
    h, w = walls.shape
    halo = int(math.ceil((radius + resolution) / resolution)) + 2
    ok = np.ones((h, w), dtype=bool)
    rows, cols = [], []
    for r0 in range(0, h, tile):
        for c0 in range(0, w, tile):
            r1, c1 = min(h, r0 + tile), min(w, c0 + tile)
            wr0, wc0 = max(0, r0 - halo), max(0, c0 - halo)
            window = walls[wr0:min(h, r1 + halo), wc0:min(w, c1 + halo)]
            if not window.any():
                continue
            clear = ndimage.distance_transform_edt(~window)[r0 - wr0:r1 - wr0, c0 - wc0:c1 - wc0] * resolution
            ok_t = clear >= radius + resolution
            ok[r0:r1, c0:c1] = ok_t
            br, bc = np.nonzero(~ok_t & (clear >= radius - resolution))
            rows.append(br + r0)
            cols.append(bc + c0)
    empty = np.zeros(0, dtype=np.int64)
    return ok, (np.concatenate(rows) if rows else empty), (np.concatenate(cols) if cols else empty)


def body_space(world: World, radius: float, resolution: float = 0.02, tile: int = TILE) -> BodySpace:
    walls, (ox, oy) = wall_cells(world, resolution)
    ok, rows, cols = _clear_cells(walls, radius, resolution, tile)
    del walls
    if rows.size:
        pts = np.stack([cell_centre(ox, cols, resolution), cell_centre(oy, rows, resolution)], 1)
        exact, _ = cKDTree(wall_samples(world.segments, 0.005)).query(pts)
        ok[rows, cols] = exact >= radius
    return BodySpace(_component_of_start(ok, world, (ox, oy), resolution), (float(ox), float(oy)), resolution)


def _component_of_start(ok: np.ndarray, world: World, origin: tuple[float, float], resolution: float) -> np.ndarray:
    """The cells of `ok` 8-connected to the start's cell (none when the start's cell is not in `ok`)."""
    ox, oy = origin
    r, c = int((world.start.y - oy) / resolution), int((world.start.x - ox) / resolution)
    if not (0 <= r < ok.shape[0] and 0 <= c < ok.shape[1]) or not ok[r, c]:
        return np.zeros_like(ok)
    try:  # half the memory of int32 labels (76 MB on GCWorld) unless there are more pockets than fit
        labels, _ = ndimage.label(ok, structure=np.ones((3, 3), dtype=bool), output=np.uint16)
    except RuntimeError:
        labels, _ = ndimage.label(ok, structure=np.ones((3, 3), dtype=bool))
    mask = labels == labels[r, c]
    return mask


def body_space_reference(world: World, radius: float, resolution: float = 0.02) -> BodySpace:
    """`body_space` with one distance transform over the whole grid (the definition; tests only)."""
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


SPACE_FORMAT = 1  # bump when body_space's definition changes: older cache files are then ignored


def space_key(world: World, radius: float, resolution: float) -> str:
    """What a body space depends on, hashed: the walls, the footprint, the start, the body's
    radius and the cell size."""
    h = hashlib.sha256(f"body-space {SPACE_FORMAT} {radius!r} {resolution!r} {world.start.x!r} {world.start.y!r} "
                       f"{tuple(float(v) for v in world.bounds)!r}".encode())
    h.update(np.ascontiguousarray(world.segments, dtype="<f8").tobytes())
    return h.hexdigest()[:24]


def save_space(space: BodySpace, path: Path, key: str) -> None:
    """An npz of the mask as bits (GCWorld's 19 M cells: ~1 MB compressed), written to a temporary
    name and renamed, so a reader never sees half of it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, bits=np.packbits(space.mask, axis=None), shape=np.array(space.mask.shape, np.int64),
                            origin=np.array(space.origin, np.float64), resolution=np.array(space.resolution),
                            key=np.array(key))
    os.replace(tmp, path)


def load_space(path: Path, key: str) -> BodySpace | None:
    """The body space kept at `path` if it is the one `key` names (else None); never unpickles."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != key:
                return None
            h, w = (int(v) for v in z["shape"])
            bits = z["bits"]
            if bits.dtype != np.uint8 or bits.size != -(-h * w // 8):
                return None
            mask = np.unpackbits(bits, count=h * w).reshape(h, w).astype(bool)
            ox, oy = (float(v) for v in z["origin"])
            return BodySpace(mask, (ox, oy), float(z["resolution"]))
    except (OSError, KeyError, ValueError):
        return None


def load_or_make(world: World, radius: float, resolution: float = 0.02, cache: Path | None = None) -> BodySpace:
    """`body_space`, computed once per world: kept in `cache` (a folder) under its key."""
    if cache is None:
        return body_space(world, radius, resolution)
    key = space_key(world, radius, resolution)
    path = Path(cache) / f"body-space-{key}.npz"
    space = load_space(path, key)
    if space is None:
        space = body_space(world, radius, resolution)
        save_space(space, path, key)
    return space
