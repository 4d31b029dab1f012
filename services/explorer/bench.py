"""`semaforr bench explore`: exploration figures over seeds, on a world or on freshly generated floors.

The paper gives the start position (GCWorld: the elevators) but no heading, and its simulator
is exact; so each seed draws the start heading (uniform, seeded) and motion stays exact. Under
a config with faults (`--noise realistic`, or `--set laser.range_noise_m=...`), each seed also
drives the simulator's seeded motion, heading and laser faults: a harder, separate figure.
Prints one row per run and the means; `--json` gives them all.
"""

from __future__ import annotations

import time

import numpy as np

from services.simulator.client import LocalSim
from services.simulator.core import Simulator, start_heading
from shared.config import Config
from shared.messages import Pose
from worlds import load_world
from worlds.native import load_areas

from .run import result_json, run_exploration

NOISE_KEYS = (("sim", "motion_noise"), ("sim", "turn_noise_rad"), ("laser", "range_noise_m"),
              ("laser", "range_noise_per_m"), ("laser", "dropout_prob"), ("laser", "spurious_prob"),
              ("laser", "angle_jitter_rad"))
FIELDS = ("hallway_coverage", "coverage", "coverage_cell_centres", "rooms_entered", "decisions", "sim_time_s", "distance_m", "passages",
          "vertices", "edges", "wall_time_s")


def explore_once(world, cfg: Config, seed: int, areas=None) -> dict:
    run_id = f"bench-{seed}"
    t0 = time.perf_counter()
    s = world.start
    start = Pose(s.x, s.y, s.theta + start_heading(seed))
    core, last, wall = run_exploration(LocalSim(Simulator(world, cfg), run_id), cfg, run_id, seed=seed,
                                       start=start)
    res = result_json(world, core, last, wall, areas)
    res["vertices"], res["edges"] = res["skeleton"]["vertices"], res["skeleton"]["edges"]
    res["total_wall_s"] = round(time.perf_counter() - t0, 3)
    return {k: res.get(k) for k in (*FIELDS, "ended_by", "hallway_coverage_per_hallway", "world")} | {
        "seed": seed, "start_heading": round(start.theta, 4)}


def noise_of(cfg: Config) -> dict | None:
    """The config's motion and laser faults that are on ({"section.field": value}), or None."""
    on = {f"{sec}.{key}": getattr(getattr(cfg, sec), key) for sec, key in NOISE_KEYS if getattr(getattr(cfg, sec), key)}
    return on or None


def bench_explore(worlds: list[str], cfg: Config, seeds: list[int], truth: str = "",
                  generate: list[int] | None = None, progress=print, generate_options: dict | None = None) -> dict:
    # the labels are the named worlds' own: a generated floor is scored by the areas it was made with
    areas = load_areas(truth) if truth else None
    jobs = [(load_world(w, cfg.robot.radius_m, cfg.sim.start), s, areas) for w in worlds for s in seeds]
    if generate:
        from worlds.generator import generate_office, generate_open_plan

        opts = {k: tuple(v) if isinstance(v, list) else v for k, v in (generate_options or {}).items()}
        kind = opts.pop("kind", "office")  # "open-plan": generate_open_plan's floors
        make = generate_open_plan if kind == "open-plan" else generate_office
        jobs += [(make(g, name=f"generated-{kind}-{g}" if kind != "office" else f"generated-{g}", **opts), s, None)
                 for g in generate for s in seeds]
    rows = []
    for world, seed, labels in jobs:
        row = explore_once(world, cfg, seed, labels)
        rows.append(row)
        progress(" ".join(f"{k}={row[k]}" for k in ("world", "seed", "start_heading", *FIELDS[:3], "sim_time_s",
                                                   "vertices",
                                                   "edges", "wall_time_s", "ended_by")))
    mean = {k: round(float(np.mean([r[k] for r in rows if r[k] is not None])), 4) for k in FIELDS
            if any(r[k] is not None for r in rows)}
    worst = {k: round(float(np.min([r[k] for r in rows if r[k] is not None])), 4)
             for k in ("hallway_coverage",) if any(r[k] is not None for r in rows)}
    return {"runs": rows, "mean": mean, "min": worst, "noise": noise_of(cfg)}
