"""`semaforr bench plan`: plans on the skeleton after exploration against the grid baseline.

Explores the world in-process (20 simulated minutes by default), then plans from the start to
each target of the world's first target list (or seeded free points), on the skeleton and on
the true grid, and prints the median and p95 times and both graphs' sizes.
"""

from __future__ import annotations

import time

import numpy as np

from services.explorer.core import skeleton_message
from services.explorer.run import run_exploration
from services.simulator.bench import sample_free_poses
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.config import Config
from worlds import load_world

from .core import SkeletonPlanner
from .grid import GridPlanner


def bench_plan(world_spec: str, cfg: Config, queries: int = 40, seed: int = 0) -> dict:
    world = load_world(world_spec, cfg.robot.radius_m, cfg.sim.start)
    core, last, _ = run_exploration(LocalSim(Simulator(world, cfg), "bench"), cfg, "bench")
    planner = SkeletonPlanner(cfg.planner)
    planner.update(skeleton_message("bench", core.skeleton, last.step, last.sim_time_s, True, core, last))
    if world.targets:
        targets = next(iter(world.targets.values()))[:queries]
    else:
        targets = [tuple(p[:2]) for p in sample_free_poses(world, cfg.robot.radius_m, queries, seed)]
    start = (world.start.x, world.start.y)
    sk_times, found, rules = [], 0, {}
    for t in targets:
        t0 = time.perf_counter()
        plan = planner.plan(start, t)
        sk_times.append(time.perf_counter() - t0)
        if plan is not None:
            found += 1
            rules[plan.target_rule] = rules.get(plan.target_rule, 0) + 1
    t0 = time.perf_counter()
    grid = GridPlanner(world, cfg.robot.radius_m, cfg.planner.grid_resolution_m)
    grid_build = time.perf_counter() - t0
    grid_times, grid_found = [], 0
    for t in targets:
        t0 = time.perf_counter()
        path = grid.plan(start, t)
        grid_times.append(time.perf_counter() - t0)
        grid_found += path is not None
    sk, gr = np.array(sk_times) * 1e3, np.array(grid_times) * 1e3
    return {"world": world.name, "queries": len(targets),
            "skeleton": {"vertices": len(core.skeleton.regions), "edges": len(core.skeleton.edges),
                         "median_ms": round(float(np.median(sk)), 4), "p95_ms": round(float(np.percentile(sk, 95)), 4),
                         "plans_found": found, "target_rules": rules},
            "grid": {"resolution_m": cfg.planner.grid_resolution_m, "vertices": grid.vertices, "edges": grid.edges,
                     "build_s": round(grid_build, 3), "median_ms": round(float(np.median(gr)), 3),
                     "p95_ms": round(float(np.percentile(gr, 95)), 3), "plans_found": int(grid_found)}}
