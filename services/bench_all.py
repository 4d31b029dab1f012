"""`semaforr bench all WORLD`: the micro-figures in one table, each measured here and now.

Laser scan (against its exact reference), exploration speed (simulated seconds per wall
second), one decision (advisors and arbiter), a plan on the skeleton against the grid baseline,
the Zenoh round trip per decision (the same run over the five services), and the peak memory
of a whole run (a `semaforr run` process's maximum resident set). Wall times depend on the
machine; the table says which one.
"""

from __future__ import annotations

import os
import platform
import resource
import subprocess
import sys
import time


def _machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def peak_memory_mb(argv: list[str], env=None) -> tuple[float, float, int]:
    """(peak resident MB, wall s, exit code) of one child process (Linux reports KB)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(peak, before) / 1024.0, wall, proc.returncode


def bench_all(world_spec: str, targets: str, cfg, seed: int = 0, zenoh: bool = True, progress=print,
              env=None, config_args: list[str] = ()) -> dict:
    """`config_args`: the --config / --set flags the services over Zenoh and the measured run get."""
    from services.arbiter.run import run_task
    from services.launch import Plan, run_system
    from worlds import task_targets
    from services.explorer.bench import explore_once
    from services.planner.bench import bench_plan
    from services.simulator.bench import bench_laser
    from worlds import load_world

    rows: list[tuple[str, str, str]] = []
    world = load_world(world_spec, cfg.robot.radius_m, cfg.sim.start)
    progress("laser ...")
    las = bench_laser(world_spec, cfg, scans=500, reference_scans=20, seed=seed)
    rows.append(("laser scan, median", f"{las['median_ms']:.3f}", "ms"))
    rows.append(("laser scan, worst deviation from the exact reference", f"{las['max_deviation_m']:.2g}", "m"))
    progress("exploration ...")
    ex = explore_once(world, cfg, seed)
    rows.append(("exploration speed", f"{ex['sim_time_s'] / max(1e-9, ex['wall_time_s']):.0f}",
                 "simulated s per wall s"))
    rows.append(("exploration, wall time", f"{ex['wall_time_s']:.1f}", "s"))
    progress("plans ...")
    pl = bench_plan(world_spec, cfg, queries=40, seed=seed)
    rows.append(("plan on the skeleton, median", f"{pl['skeleton']['median_ms']:.3f}", "ms"))
    rows.append(("plan on the grid baseline, median", f"{pl['grid']['median_ms']:.3f}", "ms"))
    progress("a whole run in one process ...")
    tl = task_targets(world, targets, cfg.navigation)
    local = run_task(world, cfg, tl, seed=seed)
    rows.append(("decision (advisors + arbiter), median", f"{local['decision_ms']['median']:.3f}", "ms"))
    rows.append(("decision, p95", f"{local['decision_ms']['p95']:.3f}", "ms"))
    rows.append((f"whole run ({len(tl)} targets, exploration included), wall", f"{local['wall_time_s']:.1f}", "s"))
    out = {"world": world.name, "targets": targets, "machine": _machine()}
    if zenoh:
        progress("the same run over Zenoh (five services) ...")
        import uuid

        minutes = ["--set", f"explorer.minutes={cfg.explorer.minutes}"]
        remote = run_system(Plan(world_spec, targets, f"bench-{uuid.uuid4().hex[:8]}",
                                 config_args=[*config_args, *minutes], seed=seed), keep=False)
        rows.append(("Zenoh round trip per decision (median over the in-process one)",
                     f"{remote['decision_ms']['median'] - local['decision_ms']['median']:.3f}", "ms"))
        rows.append(("same trajectory over Zenoh", str(remote["trajectory_sha256"] == local["trajectory_sha256"]), ""))
    progress("peak memory of a run ...")
    peak, wall, code = peak_memory_mb([sys.executable, "-m", "services.cli", "run", world_spec, "--targets", targets,
                                       "--seed", str(seed), "--json", "-", *config_args,
                                       "--set", f"explorer.minutes={cfg.explorer.minutes}"],
                                      env=env)
    rows.append(("peak memory of a run (max resident set)", f"{peak:.0f}", "MB"))
    out["rows"] = [{"figure": f, "value": v, "unit": u} for f, v, u in rows]
    return out


def table(out: dict) -> str:
    lines = [f"{out['world']} ({out['targets']}), {out['machine']}", "", "| figure | value | unit |", "|---|---:|---|"]
    lines += [f"| {r['figure']} | {r['value']} | {r['unit']} |" for r in out["rows"]]
    return "\n".join(lines)

