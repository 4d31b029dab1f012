"""A whole run in one process: explore (unless ablated), then a task of targets. The JSON of a run.

This wires the same cores the services run (simulator, explorer, planner, advisors, arbiter)
in one process; the five-process wiring over Zenoh is the next step of the Navigation issue.
"""

from __future__ import annotations

import time

from services.advisors import load_advisors
from services.explorer.core import HLCExplorer
from services.explorer.evaluate import free_cells, model_cells
from services.explorer.grid import PassageGrid
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.config import Config
from worlds.model import World

from .tasks import Navigator


def coverage_of(world: World, skeleton, cell_m: float = 1.0) -> float:
    grid = PassageGrid(world.bounds, cell_m)
    free = free_cells(world, grid)
    return float((model_cells(skeleton, grid) & free).sum() / max(1, free.sum()))


def run_task(world: World, cfg: Config, targets: list[tuple[float, float]], seed: int = 0,
             ablation: bool = False, run_id: str = "run", progress=None) -> dict:
    """`progress(targets_done, reached_so_far)` is called after each target (a progress bar)."""
    t_wall = time.perf_counter()
    sim = LocalSim(Simulator(world, cfg), run_id)
    view = sim.reset(seed=seed)
    skeleton = path = views = None
    explore_time = explore_dist = 0.0
    if not ablation:
        core = HLCExplorer(world.bounds, cfg)
        while (action := core.decide(view)) is not None:
            view = sim.act(view.step, action)
        skeleton, path = core.skeleton, core.path
        views = {d.step: (d.theta, d.ranges) for d in core.points}
        explore_time, explore_dist = view.sim_time_s, core.distance_m
    tier1, tier3 = load_advisors(cfg)
    nav = Navigator(cfg, tier1, tier3, seed=seed, skeleton=skeleton, path=path, views=views)
    coverage_initial = coverage_of(world, nav.skeleton)
    plan_times = []
    for target in targets:
        t0 = time.perf_counter()
        nav.begin(target, view)
        plan_times.append(time.perf_counter() - t0)
        while (action := nav.decide(view)) is not None:
            view = sim.act(view.step, action)
        if progress is not None:
            progress(len(nav.records), sum(r.reached for r in nav.records))
    records = nav.records
    reached = sum(r.reached for r in records)
    decisions = sum(nav.decisions_by_tier.values())
    return {
        "world": world.name, "seed": seed, "ablation": ablation,
        "targets_total": len(records), "targets_reached": reached,
        "success_rate": round(reached / max(1, len(records)), 4),
        "travel_time_s": round(sum(r.time_s for r in records), 3),
        "distance_m": round(sum(r.distance_m for r in records), 3),
        "exploration_time_s": round(explore_time, 3), "exploration_distance_m": round(explore_dist, 3),
        "coverage_initial": round(coverage_initial, 4), "coverage_final": round(coverage_of(world, nav.skeleton), 4),
        "heuristic_fraction": round(nav.decisions_by_tier.get(3, 0) / max(1, decisions), 4),
        "decisions_by_tier": {str(k): v for k, v in sorted(nav.decisions_by_tier.items())},
        "planning_time_s": round(sum(plan_times) / max(1, len(plan_times)), 6),
        "skeleton": {"vertices": len(nav.skeleton.regions), "edges": len(nav.skeleton.edges)},
        "collisions": sum(r.collisions for r in records),
        "wall_time_s": round(time.perf_counter() - t_wall, 3),
        "per_target": [{"target": list(r.target), "reached": r.reached, "actions": r.actions,
                        "time_s": round(r.time_s, 3), "distance_m": round(r.distance_m, 3),
                        **({"reason": r.reason} if not r.reached else {}),
                        "plan_regions": r.plan_regions, "plan_rules": list(r.plan_rules)} for r in records],
    }
