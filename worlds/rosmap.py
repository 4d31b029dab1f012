"""Importer for ROS map_server maps: a YAML file beside a PGM/PNG occupancy image.

```yaml
image: willow-full-0.05.pgm   # relative to this YAML's folder (or absolute)
resolution: 0.05              # metres per pixel
origin: [0.0, 0.0, 0.0]       # pose of the lower-left pixel's outer corner: x, y, yaw
negate: 0                     # 1: white is occupied
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary                 # optional: trinary (default), scale, raw
start: [x, y, theta]          # optional, a semaforr extension (map_server has no start)
```

Cells are classified as map_server does (ROS 1 image_loader / Nav2 map_io): a pixel's value v
is the mean of its colour channels, p = (255 - v) / 255 (v / 255 with `negate`); p >
occupied_thresh is occupied, p < free_thresh is free, anything between is unknown in trinary
mode and a graded cost in scale mode. In raw mode the pixel (after `negate`) *is* the
occupancy value: 0..100 percent, above 100 unknown; a cell is free when value / 100 <
free_thresh.

Walls: unknown cells stop the laser and the body exactly as occupied ones do (the grey around
a laser-built map is not floor), so every edge between a free cell and a non-free cell becomes
wall, the map's outer border included, and collinear runs of such edges are merged into one
segment per run.

Yaw: map_server stores it but most consumers ignore it; here a nonzero yaw rotates the whole
map (walls, bounds, the chosen start) about the origin point, which is what the pose means.

Start: the optional `start` key; else the free cell of largest clearance in the largest
enclosed free region (4-connected), the first such cell in row order: deterministic. Free space
outside the building (common: the area around it drawn white) is not a start: free space
reached from the map's border without passing an opening narrower than `OPENING_M` (a door, a
gap) is outside, though an open door joins it to the building; and a region that touches the
border is passed over for one that does not (at least a quarter the size of the largest).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from shared.geometry import cell_centre

from .model import StartPose, World, WorldError, check_extent, shown
from .native import _number, read_yaml

MODES = ("trinary", "scale", "raw")
_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
# The largest image read (8192 x 8192): its grey levels alone take half a gigabyte as float64.
MAX_MAP_PIXELS = 8192 * 8192
# Outside free space comes in only through openings at least this wide (metres): doors and
# double doors are narrower, so an open door does not make the building's inside "outside".
OPENING_M = 2.5


def _triple(path: str, where: str, value: Any, what: str) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise WorldError(path, where, f"expected [{what}], got {shown(value)}")
    return tuple(_number(path, f"{where}[{i}]", v) for i, v in enumerate(value))  # type: ignore[return-value]


def read_pixels(image_path: Path, yaml_path: str) -> np.ndarray:
    """Grey value per pixel, 0..255, row 0 the image's top row: the mean of the colour
    channels, as map_server takes it (alpha plays no part in telling free from non-free).

    The size in the image's header is checked before any pixel is decoded: an image of more
    than MAX_MAP_PIXELS, or of none, is refused.
    """
    from PIL import Image

    try:
        with Image.open(image_path) as im:
            width, height = im.size
            if width < 1 or height < 1 or width * height > MAX_MAP_PIXELS:
                raise WorldError(yaml_path, "image", f"{image_path} is {width} x {height} pixels; "
                                 f"1 to {MAX_MAP_PIXELS:,} pixels are read")
            im.load()
            if im.mode in ("I", "I;16", "I;16B", "F"):  # 16-bit PGM: scale to 8 bits
                grey = np.asarray(im, dtype=np.float64)
                return grey * (255.0 / 65535.0) if grey.max(initial=0) > 255 else grey
            if im.mode in ("L", "LA", "1"):
                return np.asarray(im.convert("L"), dtype=np.float64)
            rgb = np.asarray(im.convert("RGB"), dtype=np.float64)
    except FileNotFoundError:
        raise WorldError(yaml_path, "image", f"no such image file: {image_path}") from None
    except WorldError:
        raise
    except Exception as exc:  # noqa: BLE001 - PIL's decoders raise OSError, ValueError, SyntaxError,
        # struct.error, DecompressionBombError, ... for a damaged file: all mean "not an image"
        raise WorldError(yaml_path, "image", f"cannot read {image_path} as an image: "
                         f"{type(exc).__name__}: {exc}") from None
    return rgb.mean(axis=2)


def classify(grey: np.ndarray, negate: bool, occupied_thresh: float, free_thresh: float,
             mode: str = "trinary") -> tuple[np.ndarray, np.ndarray]:
    """(free, occupied) boolean masks, image row order, by map_server's rules."""
    v = 255.0 - grey if negate else grey
    if mode == "raw":
        free = v / 100.0 < free_thresh
        occupied = (v <= 100.0) & (v / 100.0 > occupied_thresh)
        return free, occupied
    p = (255.0 - v) / 255.0
    return p < free_thresh, p > occupied_thresh


def boundary_segments(free: np.ndarray, resolution: float) -> np.ndarray:
    """Wall segments along every edge between a free and a non-free cell, merged into runs.

    `free` is in map order: row 0 at the bottom (y up), column 0 at the left. Coordinates are
    metres from the lower-left corner of cell (0, 0). Cells outside the grid count as non-free.
    """
    f = np.pad(free.astype(bool), 1, constant_values=False)
    out = []
    # Horizontal edges: between map rows r-1 and r (y = r * res), for r = 0..H.
    h_edge = f[1:, 1:-1] != f[:-1, 1:-1]          # (H+1, W)
    out.append(_runs(h_edge, resolution, horizontal=True))
    # Vertical edges: between columns c-1 and c (x = c * res), for c = 0..W.
    v_edge = (f[1:-1, 1:] != f[1:-1, :-1]).T       # (W+1, H)
    out.append(_runs(v_edge, resolution, horizontal=False))
    return np.concatenate(out) if out else np.zeros((0, 4))


def _runs(edge: np.ndarray, resolution: float, horizontal: bool) -> np.ndarray:
    """Merge consecutive True cells along each row of `edge` into [line, begin, end) runs."""
    padded = np.pad(edge, ((0, 0), (1, 1)), constant_values=False).astype(np.int8)
    d = np.diff(padded, axis=1)
    line_b, begin = np.nonzero(d == 1)
    _, end = np.nonzero(d == -1)  # row-major order pairs each begin with its end
    line = line_b * resolution
    a, b = begin * resolution, end * resolution
    if horizontal:
        return np.column_stack([a, line, b, line]).astype(np.float64)
    return np.column_stack([line, a, line, b]).astype(np.float64)


def outside(free: np.ndarray, opening_cells: float) -> np.ndarray:
    """Free cells outside the building: those reached from the map's border through free space
    without passing an opening narrower than `opening_cells` (cells), grown back by half that so
    the outside reaches the walls. A building whose doors are drawn open is not outside, though
    its free space touches the free space around it."""
    half = opening_cells / 2
    clear = ndimage.distance_transform_edt(free)  # cells to the nearest non-free cell
    wide = free & (clear > half)
    labels, n = ndimage.label(wide)
    if n == 0:
        return np.zeros_like(free)
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    reached = np.isin(labels, edge[edge > 0])
    near = ndimage.distance_transform_edt(~reached) <= half + 1
    return free & near


def choose_start(free: np.ndarray, opening_cells: float = np.inf) -> tuple[int, int]:
    """(row, col), map order, of the largest-clearance cell of the largest enclosed free region.
    Free space outside the building (`outside`, through openings of at least `opening_cells`) is
    left out. Of the rest, a region touching the map's border (a narrow margin around the
    building) is not enclosed, unless every region at least a quarter the size of the largest
    touches it: a map cropped to the building has its own floor at the border."""
    inner = free & ~outside(free, opening_cells) if np.isfinite(opening_cells) else free
    labels, n = ndimage.label(inner)
    if n == 0:
        labels, n = ndimage.label(free)
    if n == 0:
        raise ValueError("no free cell")
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    enclosed = sizes.copy()
    enclosed[edge] = 0
    enclosed[enclosed < sizes.max() / 4] = 0
    biggest = labels == int(np.argmax(enclosed if enclosed.any() else sizes))
    room = ndimage.distance_transform_edt(np.pad(free, 1, constant_values=False))[1:-1, 1:-1]
    room = np.where(biggest, room, -1.0)
    r, c = np.unravel_index(int(np.argmax(room)), room.shape)
    return int(r), int(c)


def parse_rosmap(doc: Any, path: str | Path) -> World:
    path = Path(path)
    p = str(path)
    if not isinstance(doc, dict):
        raise WorldError(p, "<root>", "expected a mapping at the top level")
    for key in _REQUIRED:
        if key not in doc:
            raise WorldError(p, key, "missing (a map_server YAML needs image, resolution, origin, "
                             "negate, occupied_thresh, free_thresh)")
    image = doc["image"]
    if not isinstance(image, str) or not image:
        raise WorldError(p, "image", f"expected an image file name, got {shown(image)}")
    res = _number(p, "resolution", doc["resolution"])
    if res <= 0:
        raise WorldError(p, "resolution", f"must be positive metres per pixel, got {res:g}")
    ox, oy, yaw = _triple(p, "origin", doc["origin"], "x, y, yaw")
    negate = doc["negate"]
    if isinstance(negate, bool):
        negate = int(negate)
    if negate not in (0, 1) or isinstance(negate, float):
        raise WorldError(p, "negate", f"expected 0 or 1, got {shown(doc['negate'])}")
    occ = _number(p, "occupied_thresh", doc["occupied_thresh"])
    fre = _number(p, "free_thresh", doc["free_thresh"])
    for key, val in (("occupied_thresh", occ), ("free_thresh", fre)):
        if not 0.0 <= val <= 1.0:
            raise WorldError(p, key, f"must lie in [0, 1], got {val:g}")
    if fre >= occ:
        raise WorldError(p, "free_thresh", f"must be below occupied_thresh ({occ:g}), got {fre:g}")
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise WorldError(p, "mode", f"expected one of {', '.join(MODES)}, got {shown(mode)}")
    name = doc.get("name", path.parent.name if path.stem == "map" else path.stem)
    if not isinstance(name, str) or not name:
        raise WorldError(p, "name", f"expected a non-empty string, got {shown(name)}")

    image_path = Path(image) if Path(image).is_absolute() else path.parent / image
    try:
        is_file = image_path.is_file()
    except OSError as exc:  # a name too long for the file system, ...
        raise WorldError(p, "image", f"cannot use {shown(image)} as an image file: {exc.strerror or exc}") from None
    if not is_file:
        raise WorldError(p, "image", f"no such image file: {image_path}")
    grey = read_pixels(image_path, p)
    free_img, _ = classify(grey, bool(negate), occ, fre, mode)
    free = free_img[::-1]  # image row 0 is the map's top; map row 0 is its bottom (y up)
    if not free.any():
        raise WorldError(p, "image", f"{image_path} has no free cell (p < free_thresh {fre:g})")
    height, width = free.shape
    check_extent(p, "resolution", (0.0, 0.0, width * res, height * res))  # the image's pixels at res

    cos_y, sin_y = math.cos(yaw), math.sin(yaw)

    def to_world(lx: np.ndarray, ly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return ox + cos_y * lx - sin_y * ly, oy + sin_y * lx + cos_y * ly

    local = boundary_segments(free, res)
    x0, y0 = to_world(local[:, 0], local[:, 1])
    x1, y1 = to_world(local[:, 2], local[:, 3])
    segments = np.ascontiguousarray(np.column_stack([x0, y0, x1, y1]))
    cx, cy = to_world(np.array([0.0, width * res, width * res, 0.0]), np.array([0.0, 0.0, height * res, height * res]))
    bounds = (float(cx.min()), float(cy.min()), float(cx.max()), float(cy.max()))
    check_extent(p, "origin", bounds)  # the map moved (or turned) to a place floats cannot hold

    if "start" in doc:
        sx, sy, sth = _triple(p, "start", doc["start"], "x, y, theta")
        # Back into the map's frame to find the cell under the start.
        lx = cos_y * (sx - ox) + sin_y * (sy - oy)
        ly = -sin_y * (sx - ox) + cos_y * (sy - oy)
        fc, fr = lx / res, ly / res
        on_map = 0 <= fc < width and 0 <= fr < height  # tested as floats: far off the map is inf
        if not on_map or not free[int(fr), int(fc)]:
            raise WorldError(p, "start", f"no free space at ({sx:g}, {sy:g}): that cell is occupied, "
                             "unknown or off the map")
        start = StartPose(sx, sy, sth)
    else:
        row, col = choose_start(free, OPENING_M / res)
        sx, sy = to_world(np.array([cell_centre(0.0, col, res)]), np.array([cell_centre(0.0, row, res)]))
        start = StartPose(float(sx[0]), float(sy[0]), float(yaw))

    return World(name=name, segments=segments, start=start, bounds=bounds, source=p)


def load_rosmap(path: str | Path) -> World:
    return parse_rosmap(read_yaml(str(path)), path)


# map_saver's grey levels: free white, occupied black, unknown the grey between the thresholds
SAVED_FREE, SAVED_OCCUPIED, SAVED_UNKNOWN = 254, 0, 205


def save_rosmap(yaml_path: str | Path, cells: np.ndarray, origin: tuple[float, float], resolution_m: float,
                start: tuple[float, float, float] | None = None) -> tuple[Path, Path]:
    """Write an occupancy grid as map_server reads it (what Nav2's map_saver writes): a PGM
    beside a YAML in trinary mode. `cells` are occupancy rows from the origin up (y), columns
    along x: 0 free, 100 occupied, -1 unknown (nav_msgs/OccupancyGrid's values; anything from
    1 to 99 counts as occupied above 65). The image's top row is the grid's last row, as map_server
    flips it back. `start` adds the semaforr `start` key. Returns (yaml, pgm)."""
    from PIL import Image

    yaml_path = Path(yaml_path)
    pgm = yaml_path.with_suffix(".pgm")
    cells = np.asarray(cells)
    grey = np.full(cells.shape, SAVED_UNKNOWN, np.uint8)
    grey[(cells >= 0) & (cells <= 19)] = SAVED_FREE  # p < free_thresh 0.196
    grey[cells >= 65] = SAVED_OCCUPIED  # p > occupied_thresh 0.65
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(grey[::-1]).save(pgm)
    lines = [f"image: {pgm.name}", f"resolution: {resolution_m:g}",
             f"origin: [{origin[0]:.6g}, {origin[1]:.6g}, 0.0]", "negate: 0", "occupied_thresh: 0.65",
             "free_thresh: 0.196", "mode: trinary"]
    if start is not None:
        lines.append(f"start: [{start[0]:.6g}, {start[1]:.6g}, {start[2]:.6g}]  # a semaforr extension")
    yaml_path.write_text("\n".join(lines) + "\n")
    return yaml_path, pgm
