"""Target lists drawn for a world that has none (a user's own map_server map, Willow): seeded,
uniform over where the body's centre can go from the start, on the true map.

This is the experimenter's tool, as the authors' target lists were: it reads the true map to
make a task, the way `semaforr world reach` does to score one. The robot never sees it.
Each list's targets lie at least `min_gap_m` apart and `start_gap_m` from the start; a list is
written as a SemaFORR target file (one `x y` per line, metres), which every command that takes
`--targets` or `--tasks` reads.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shared.geometry import cell_centre

from .model import World
from .reach import BodySpace


class TargetsError(ValueError):
    """A request no drawing can meet (the body has nowhere to go, or the lists cannot fit)."""


def draw_targets(space: BodySpace, start: tuple[float, float], lists: int, count: int, seed: int,
                 min_gap_m: float = 1.0, start_gap_m: float = 2.0) -> list[list[tuple[float, float]]]:
    """`lists` lists of `count` targets each, every one a cell centre of `space` (rounded to the
    millimetre), drawn uniformly by a generator seeded with `seed`."""
    if lists < 1 or count < 1:
        raise TargetsError(f"lists and count must be at least 1 (got {lists} and {count})")
    rows, cols = np.nonzero(space.mask)
    if rows.size == 0:
        raise TargetsError("the body's centre can go nowhere from the start (no free cell clears its radius)")
    ox, oy = space.origin
    xs = cell_centre(ox, cols, space.resolution)
    ys = cell_centre(oy, rows, space.resolution)
    far = np.hypot(xs - start[0], ys - start[1]) >= start_gap_m
    xs, ys = xs[far], ys[far]
    if xs.size == 0:
        raise TargetsError(f"no free cell lies {start_gap_m} m or more from the start")
    rng = np.random.default_rng(seed)
    cell = max(min_gap_m, 1e-6)  # a hash of gap-sized cells: a point's near ones lie in the 3 x 3 round it
    out = []
    for k in range(lists):
        picked: list[tuple[float, float]] = []
        near: dict[tuple[int, int], list[tuple[float, float]]] = {}
        for i in rng.integers(xs.size, size=min(count * 200, 4 * xs.size + count)):
            x, y = round(float(xs[i]), 3), round(float(ys[i]), 3)
            cx, cy = int(math.floor(x / cell)), int(math.floor(y / cell))
            if any(math.hypot(x - px, y - py) < min_gap_m
                   for a in (cx - 1, cx, cx + 1) for b in (cy - 1, cy, cy + 1) for px, py in near.get((a, b), ())):
                continue
            picked.append((x, y))
            near.setdefault((cx, cy), []).append((x, y))
            if len(picked) == count:
                break
        if len(picked) < count:
            raise TargetsError(f"list {k + 1}: only {len(picked)} of {count} targets fit {min_gap_m} m apart "
                               f"in the body's free space")
        out.append(picked)
    return out


def write_target_files(world: World, target_lists: list[list[tuple[float, float]]], out_dir: str | Path,
                       seed: int, body_width_m: float) -> list[Path]:
    """Each list as `OUT/targets-K.conf` (K from 1), with a comment saying how it was drawn."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, pts in enumerate(target_lists, start=1):
        p = out / f"targets-{k}.conf"
        head = (f"# {len(pts)} targets for {world.name}, list {k} of {len(target_lists)}: drawn by "
                f"`semaforr world targets`, seed {seed}, uniform over where a {body_width_m:g} m body's "
                f"centre can go from the start ({world.start.x:g}, {world.start.y:g})\n")
        p.write_text(head + "".join(f"{x:.3f} {y:.3f}\n" for x, y in pts), encoding="utf-8")
        paths.append(p)
    return paths
