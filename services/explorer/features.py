"""Table 1: the features HLC records at every decision point.

Distance in front (mean, max, min), to the left (mean, max), to the right (mean, max), and over
the whole view (mean, max, min, median, std). The sectors are in `ExplorerConfig`.
"""

from __future__ import annotations

import numpy as np

from shared.config import ExplorerConfig
from shared.messages import View
from shared.perception import robust_ranges

FEATURE_NAMES = ("front_mean", "front_max", "front_min", "left_mean", "left_max", "right_mean", "right_max",
                 "view_mean", "view_max", "view_min", "view_median", "view_std")


def sector_masks(angles: np.ndarray, cfg: ExplorerConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    front = np.abs(angles) <= cfg.front_half_angle_rad
    left = np.abs(angles - cfg.side_angle_rad) <= cfg.side_half_angle_rad
    right = np.abs(angles + cfg.side_angle_rad) <= cfg.side_half_angle_rad
    return front, left, right


def features_of(ranges: np.ndarray, angles: np.ndarray, cfg: ExplorerConfig) -> np.ndarray:
    """The 12 Table 1 features of one scan, in FEATURE_NAMES order (metres)."""
    r = np.asarray(ranges, dtype=np.float64)
    front, left, right = sector_masks(angles, cfg)
    f, lft, rgt = r[front], r[left], r[right]
    return np.array([f.mean(), f.max(), f.min(), lft.mean(), lft.max(), rgt.mean(), rgt.max(),
                     r.mean(), r.max(), r.min(), np.median(r), r.std()])


def view_features(view: View, cfg: ExplorerConfig) -> np.ndarray:
    """The features of a view's robust ranges (`shared.perception.robust_ranges`): a dropout would
    make a maximum 25 m, a spurious beam a minimum; an exact scan is its own ranges."""
    return features_of(robust_ranges(view), view.angles(), cfg)
