"""Tiny worlds built by hand, and seeded action sequences to drive a simulator with."""

from __future__ import annotations

import numpy as np

from shared.messages import Action
from worlds.model import StartPose, World


def box_world(w=30.0, h=3.0, extra=()) -> World:
    segs = [[0, 0, w, 0], [w, 0, w, h], [w, h, 0, h], [0, h, 0, 0], *extra]
    return World("box", np.array(segs, dtype=float), StartPose(2.0, h / 2, 0.0), (0, 0, w, h))


def cluttered_world(seed=3, n_posts=40) -> World:
    """A 40 x 30 m room with seeded posts made of short pieces, and a polygonal rim."""
    rng = np.random.default_rng(seed)
    segs = [[0, 0, 40, 0], [40, 0, 40, 30], [40, 30, 0, 30], [0, 30, 0, 0]]
    for _ in range(n_posts):
        cx, cy, r = rng.uniform(3, 37), rng.uniform(3, 27), rng.uniform(0.2, 1.0)
        k = rng.integers(3, 24)
        a = np.linspace(0, 2 * np.pi, k + 1) + rng.uniform(0, 1)
        pts = np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1)
        segs += [[*pts[i], *pts[i + 1]] for i in range(k)]
    return World("cluttered", np.array(segs, dtype=float), StartPose(1.5, 1.5, 0.3), (0, 0, 40, 30))


def random_actions(n, seed=0):
    rng = np.random.default_rng(seed)
    kinds = ["forward"] * 5 + ["left", "right", "pause"]
    out = []
    for _ in range(n):
        k = kinds[rng.integers(len(kinds))]
        out.append(Action(k, 0 if k == "pause" else int(rng.integers(6 if k == "forward" else 4))))
    return out
