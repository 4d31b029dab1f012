"""Plane geometry every service shares: angles and grid cells.

Angles are radians, counter-clockwise (REP-103). Every angle the project wraps, a pose's
heading as much as a difference of two headings, is wrapped by `wrap_angle` into [-pi, pi).

Grids are axis-aligned, with square cells of side `cell` (metres) and cell 0 starting at
`origin` along each axis; `cell_centre` and `cell_index` work one axis at a time, so a grid
indexed [x, y] and one indexed [row = y, col = x] use them alike.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """The angle `a` (a float or an array) wrapped into [-pi, pi): pi itself maps to -pi.

    Python's and numpy's `%` take the sign of the divisor, so `(a + pi) % 2pi` lies in
    [0, 2pi) for every finite `a`, and the result is exact up to the rounding of `a + pi`.
    One convention everywhere matters at exactly +-pi, which turns of 90 degrees reach: a
    heading of pi and one of -pi give the same direction but not the same sine's sign.
    """
    return (a + math.pi) % TWO_PI - math.pi


def cell_centre(origin, index, cell: float):
    """The coordinate of the centre of cell `index` (an int or an array of them) along one axis."""
    return origin + (index + 0.5) * cell


def cell_index(origin: float, coord, cell: float):
    """The cell that coordinate `coord` falls in along one axis: floor((coord - origin) / cell),
    an int for a number, an int64 array for an array. A coordinate on a cell border belongs
    to the cell above it; one below `origin` gets a negative index (the caller checks bounds)."""
    if isinstance(coord, np.ndarray):
        return np.floor((coord - origin) / cell).astype(np.int64)
    return int(math.floor((coord - origin) / cell))
