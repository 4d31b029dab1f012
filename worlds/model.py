"""The in-memory world every importer produces and every service reads.

A world is a set of wall segments in metres (REP-103 frame: x right on the map, y up,
angles counter-clockwise), a robot start pose, named target lists, optional bounds and
optional ground truth: labelled areas (hallway, room, doorway) the generator writes so the
explorer's passage detection can be scored later.
"""

from __future__ import annotations

import math
import reprlib
from dataclasses import dataclass, field

import numpy as np

from shared.errors import FileFieldError

AREA_KINDS = ("hallway", "room", "doorway")

# The largest world accepted, metres a side. Every service grids the floor (the sensed map at
# 0.1 m, world info's free area), so a file claiming a larger one is refused up front rather
# than left to allocate a raster of billions of cells.
MAX_EXTENT_M = 1000.0
# Nor may it lie further than this from the origin (UTM coordinates are well inside): far out,
# floats cannot tell a wall's ends apart.
MAX_COORDINATE_M = 1e9


class WorldError(FileFieldError):
    """A world file that cannot be used: names the file, the field and the problem."""


_SHOWN = reprlib.Repr()
_SHOWN.maxlevel, _SHOWN.maxlist, _SHOWN.maxdict, _SHOWN.maxstring, _SHOWN.maxother = 3, 6, 6, 60, 60


def shown(value: object) -> str:
    """A value as an error message quotes it: its repr, cut short (a bad file's value may be a
    list of thousands, or lists nested deeper than Python can print)."""
    try:
        return _SHOWN.repr(value)
    except ValueError:  # an int past Python's 4300-digit str limit
        if isinstance(value, int):
            return f"<an integer of {int(value.bit_length() * 0.30103)}+ digits>"
        return "<unprintable>"


def check_extent(path: str, where: str, bounds: tuple[float, float, float, float]) -> None:
    """Refuse a box that is not finite, larger than MAX_EXTENT_M a side or further than
    MAX_COORDINATE_M from the origin."""
    xmin, ymin, xmax, ymax = bounds
    width, height = xmax - xmin, ymax - ymin
    box = f"[{xmin:g}, {ymin:g}, {xmax:g}, {ymax:g}]"
    if not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax, width, height)):
        raise WorldError(path, where, f"the world's extent {box} is not finite")
    if max(abs(xmin), abs(ymin), abs(xmax), abs(ymax)) > MAX_COORDINATE_M:
        raise WorldError(path, where, f"the world's extent {box} lies beyond {MAX_COORDINATE_M:g} m "
                         "from the origin")
    if max(width, height) > MAX_EXTENT_M:
        raise WorldError(path, where, f"the world would be {width:g} m x {height:g} m; at most "
                         f"{MAX_EXTENT_M:g} m a side is accepted")


@dataclass(frozen=True)
class Area:
    """A labelled axis-aligned rectangle of ground truth, [x0, y0, x1, y1] in metres."""

    kind: str
    rect: tuple[float, float, float, float]
    name: str = ""

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = self.rect
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)


@dataclass(frozen=True)
class StartPose:
    x: float
    y: float
    theta: float = 0.0


@dataclass(frozen=True)
class LaserSpec:
    """Laser limits a world file may carry (Menge's robot profile does)."""

    angle_min: float
    angle_increment: float
    beams: int
    range_max: float


@dataclass(frozen=True)
class World:
    name: str
    segments: np.ndarray  # (N, 4) float64: x0, y0, x1, y1 in metres
    start: StartPose
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax
    targets: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    areas: tuple[Area, ...] = ()
    laser: LaserSpec | None = None
    source: str = ""

    @property
    def width_m(self) -> float:
        return self.bounds[2] - self.bounds[0]

    @property
    def height_m(self) -> float:
        return self.bounds[3] - self.bounds[1]


def bounds_of(segments: np.ndarray, margin: float = 0.0) -> tuple[float, float, float, float]:
    xs = np.concatenate([segments[:, 0], segments[:, 2]])
    ys = np.concatenate([segments[:, 1], segments[:, 3]])
    return (float(xs.min() - margin), float(ys.min() - margin),
            float(xs.max() + margin), float(ys.max() + margin))


def clean_segments(segments: np.ndarray) -> np.ndarray:
    """Drop zero-length pieces and non-finite rows; return a contiguous float64 (N, 4) array."""
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    ok = np.isfinite(seg).all(axis=1)
    ok &= np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) > 1e-9
    return np.ascontiguousarray(seg[ok])
