"""Which skeleton regions hold a point (shared by RegionLeaver and Enter)."""

from __future__ import annotations

import numpy as np


def holding(regions: np.ndarray, x: float, y: float) -> np.ndarray:
    """Indices of the regions (x, y, radius) containing the point, nearest centre first."""
    r = np.asarray(regions, dtype=np.float64).reshape(-1, 3)
    if len(r) == 0:
        return np.zeros(0, dtype=int)
    d = np.hypot(r[:, 0] - x, r[:, 1] - y)
    inside = np.flatnonzero(d <= r[:, 2])
    return inside[np.argsort(d[inside], kind="stable")]
