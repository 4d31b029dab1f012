"""`semaforr bench sim`: the laser's speed on a world and its worst deviation from the exact reference.

Poses are drawn (seeded) from the free space reachable from the start with room for the body,
headings uniform: the situations the robot actually scans from.
"""

from __future__ import annotations

import time

import numpy as np

from shared.config import Config
from worlds import load_world
from worlds.raster import clearance, reachable_free

from .laser import Laser, reference_scan


def sample_free_poses(world, radius: float, n: int, seed: int) -> np.ndarray:
    free, (ox, oy) = reachable_free(world, 0.1)
    cells = np.argwhere(free)
    rng = np.random.default_rng(seed)
    poses = []
    while len(poses) < n and cells.size:
        cy, cx = cells[rng.integers(len(cells))]
        x, y = ox + (cx + rng.random()) * 0.1, oy + (cy + rng.random()) * 0.1
        if clearance(world, x, y) >= radius:
            poses.append((x, y, rng.uniform(-np.pi, np.pi)))
    return np.array(poses)


def bench_laser(world_spec: str, cfg: Config, scans: int = 2000, reference_scans: int = 50, seed: int = 0) -> dict:
    world = load_world(world_spec, cfg.robot.radius_m, cfg.sim.start)
    las = cfg.laser
    laser = Laser(world.segments, las.angle_min_rad, las.angle_increment_rad, las.beams, las.range_max_m,
                  las.range_min_m)
    poses = sample_free_poses(world, cfg.robot.radius_m, max(scans, reference_scans), seed)
    for x, y, th in poses[:20]:  # warm caches and numpy's dispatch before timing
        laser.scan(x, y, th)
    times = np.empty(scans)
    for k in range(scans):
        x, y, th = poses[k]
        t0 = time.perf_counter()
        laser.scan(x, y, th)
        times[k] = time.perf_counter() - t0
    worst = 0.0
    for x, y, th in poses[:reference_scans]:
        fast = laser.scan(x, y, th).astype(np.float32).astype(np.float64)  # what a View carries
        ref = reference_scan(world.segments, x, y, th, las.angle_min_rad, las.angle_increment_rad, las.beams,
                             las.range_max_m)
        worst = max(worst, float(np.abs(fast - ref).max()))
    return {"world": world.name, "segments": int(len(world.segments)), "beams": las.beams, "scans": scans,
            "median_ms": round(float(np.median(times)) * 1e3, 4),
            "p95_ms": round(float(np.percentile(times, 95)) * 1e3, 4),
            "max_deviation_m": float(f"{worst:.3g}"), "reference_scans": reference_scans}
