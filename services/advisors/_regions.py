"""Which skeleton regions hold a point (shared by RegionLeaver and Enter)."""

from __future__ import annotations

import numpy as np


_ASKED: list = [None, None, {}]  # the read-only regions asked last (held), their (address, shape), {point: answer}


def holding(regions: np.ndarray, x: float, y: float) -> np.ndarray:
    """Indices of the regions (x, y, radius) containing the point, nearest centre first (read-only).

    Several advisors ask this of one decision's regions, about the robot and the target; a
    request's regions are read-only (they come off the wire), so the answers for the regions
    asked last are kept."""
    r = np.asarray(regions, dtype=np.float64).reshape(-1, 3)
    if r.flags.writeable:
        return _holding(r, x, y)
    where = (r.__array_interface__["data"][0], r.shape)
    if _ASKED[1] != where:
        _ASKED[:] = [r, where, {}]
    known = _ASKED[2]
    point = (float(x), float(y))
    if point not in known:
        known[point] = _holding(r, *point)
        known[point].flags.writeable = False
    return known[point]


def _holding(r: np.ndarray, x: float, y: float) -> np.ndarray:
    if len(r) == 0:
        return np.zeros(0, dtype=int)
    d = np.hypot(r[:, 0] - x, r[:, 1] - y)
    inside = np.flatnonzero(d <= r[:, 2])
    return inside[np.argsort(d[inside], kind="stable")]
