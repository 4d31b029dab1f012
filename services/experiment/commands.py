"""`semaforr experiment` and `semaforr report`."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from services import console


def cmd_experiment(args) -> int:
    """SemaFORR and SemaFORR-A on every task and repetition, on a Dask cluster (local: `--jobs`
    workers; or `--cluster ADDRESS`); resumable."""
    if args.cluster and (args.transport != "local" or args.rrd):
        print("semaforr: error: --cluster runs the in-process runs only (not --transport zenoh or --rrd)",
              file=sys.stderr)
        return 2
    lengths = args.explore_minutes or [None]
    bad = [m for m in lengths if m is not None and not m > 0]
    if bad or len(set(lengths)) < len(lengths):
        why = f"each length must be > 0, got {bad[0]:g}" if bad else "a length is given twice"
        print(f"semaforr: error: --explore-minutes: {why}", file=sys.stderr)
        return 2
    varied = None
    if args.vary:
        from shared.config import ConfigError, apply_overrides

        from .vary import parse_vary

        try:
            if len(lengths) > 1:
                raise ValueError("vary one thing at a time: not with several --explore-minutes")
            varied = parse_vary(args.vary)
            for value in varied[1]:  # every value refused before anything runs, as a --set would be
                apply_overrides(console.config_of(args), [f"{varied[0]}={value}"])
        except (ValueError, ConfigError) as exc:
            print(f"semaforr: error: --vary: {exc}", file=sys.stderr)
            return 2
    from services.launch import child_env

    from .report import write_report
    from .runner import run_experiment

    if not args.verbose:  # the scheduler's and workers' comings and goings (read when Dask is imported,
        os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "warning")  # here and in local workers); warnings show
    out = Path(args.out)
    bar = None
    if sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(unit="run", desc="experiment")

    def progress(done: int, total: int, reached: int) -> None:
        if bar is not None:
            bar.total = total
            bar.n = done
            bar.set_postfix(reached=reached)
            bar.refresh()

    tasks = [t if not Path(t).exists() else str(Path(t).resolve()) for t in args.tasks]
    geo = {}

    more: list[str] = []  # a varied setting's --set, for the experiment under way

    def score(result: dict) -> None:  # the true map's ceiling, loaded once, when the first run is in
        from shared.config import apply_overrides
        from worlds import load_world

        from .spl import score_run

        if not geo:
            cfg = apply_overrides(console.config_of(args), more[1::2])
            geo["g"] = console.geodesics(cfg, load_world(args.world, cfg.robot.radius_m, cfg.sim.start))
        score_run(result, geo["g"])

    def one(folder: Path, minutes: float | None) -> dict:
        return run_experiment(args.world, tasks, folder, repeats=args.repeats, jobs=args.jobs, seed=args.seed,
                              explore_minutes=minutes, extra=console.config_args(args) + more, env=child_env(),
                              progress=progress, transport=args.transport, rrd=args.rrd, score=score,
                              cluster=args.cluster, say=lambda line: print(line, file=sys.stderr, flush=True),
                              png=args.png)

    if varied is not None:  # one setting at several values: an experiment each (services.experiment.vary)
        from .vary import VARY_FILE, folder_of, write_vary

        key, values = varied
        out.mkdir(parents=True, exist_ok=True)
        (out / VARY_FILE).write_text(json.dumps({"world": args.world, "tasks": tasks, "repeats": args.repeats,
                                                  "seed": args.seed, "key": key, "values": values}, indent=1))
        statuses = []
        for value in values:
            more[:] = ["--set", f"{key}={value}"]
            geo.clear()  # the body, say, may be what varies: the true map's ceiling is its own
            if bar is not None:
                bar.set_description(f"{key}={value}")
            statuses.append({"value": value, **one(folder_of(out, key, value), lengths[0])})
        if bar is not None:
            bar.close()
        geo.clear()
        for value in values:
            write_report(folder_of(out, key, value))
        print(json.dumps({"experiments": statuses, **write_vary(out)}, indent=2))
        return 1 if any(s["failed"] for s in statuses) else 0

    if len(lengths) == 1:
        status = one(out, lengths[0])
        if bar is not None:
            bar.close()
        geo.clear()  # the true map's ceiling is not needed for the report: free it first
        report = write_report(out)
        print(json.dumps({**status, **report}, indent=2))
        return 1 if status["failed"] else 0
    # how long to explore: one experiment per length, SemaFORR-A's runs run once (services.experiment.sweep)
    from .sweep import SWEEP_FILE, folder_of, share_ablated_runs, write_sweep

    out.mkdir(parents=True, exist_ok=True)
    (out / SWEEP_FILE).write_text(json.dumps({"world": args.world, "tasks": tasks, "repeats": args.repeats,
                                               "seed": args.seed, "explore_minutes": lengths}, indent=1))
    statuses = []
    for k, minutes in enumerate(lengths):
        folder = folder_of(out, minutes)
        if bar is not None:
            bar.set_description(f"explore {minutes:g} min")
        shared = share_ablated_runs(folder_of(out, lengths[0]), folder) if k else 0
        statuses.append({"explore_minutes": minutes, "semaforr_a_runs_shared": shared, **one(folder, minutes)})
    if bar is not None:
        bar.close()
    geo.clear()
    for minutes in lengths:
        write_report(folder_of(out, minutes))
    print(json.dumps({"experiments": statuses, **write_sweep(out)}, indent=2))
    return 1 if any(s["failed"] for s in statuses) else 0


def cmd_report(args) -> int:
    from .report import write_report
    from .sweep import SWEEP_FILE, folder_of, write_sweep

    out = Path(args.out)
    from .vary import VARY_FILE, write_vary
    from .vary import folder_of as value_folder

    if (out / VARY_FILE).exists():  # one setting varied: each experiment's tables, then the summary
        meta = json.loads((out / VARY_FILE).read_text())
        reports = [write_report(value_folder(out, meta["key"], v)) for v in meta["values"]
                   if (value_folder(out, meta["key"], v) / "runs").is_dir()]
        print(json.dumps({"experiments": reports, **write_vary(out)}, indent=2))
        return 0
    if (out / SWEEP_FILE).exists():  # a sweep of exploration lengths: each experiment's tables, then the summary
        lengths = json.loads((out / SWEEP_FILE).read_text())["explore_minutes"]
        reports = [write_report(folder_of(out, m)) for m in lengths if (folder_of(out, m) / "runs").is_dir()]
        print(json.dumps({"experiments": reports, **write_sweep(out)}, indent=2))
        return 0
    print(json.dumps(write_report(out), indent=2))
    return 0


def cmd_bench_score(args) -> int:
    """Score an experiment's runs again: peak memory, time, and runs whose figures changed."""
    from worlds import load_world

    from .bench import rescore
    from .spl import Geodesics

    out = Path(args.out)
    xp = json.loads((out / "experiment.json").read_text())
    cfg = console.config_of(args)
    world = load_world(xp["world"], cfg.robot.radius_m, cfg.sim.start)
    if args.cache:
        figures = rescore(out, lambda: console.geodesics(cfg, world))
    else:
        figures = rescore(out, lambda: Geodesics(world, cfg.robot.radius_m, cfg.navigation.reached_within_m, 0.02))
    print(json.dumps({"world": xp["world"], "cache": args.cache, **figures}, indent=2))
    return 1 if figures["differ"] else 0


def add_commands(c) -> None:
    xp = c.command("experiment", cmd_experiment,
                   "SemaFORR and SemaFORR-A on every task and repetition, in parallel; resumable")
    xp.add_argument("world")
    xp.add_argument("--tasks", nargs="+", required=True, help="target lists of the world or target files")
    xp.add_argument("--repeats", type=int, default=5)
    xp.add_argument("--explore-minutes", type=float, nargs="+", default=None, metavar="M",
                    help="SemaFORR explores for at most M simulated minutes (default: explorer.minutes, 20); "
                         "several lengths (e.g. 5 10 20): one experiment each in OUT/explore-<M>min/, SemaFORR-A's "
                         "runs run once and shared, and OUT/exploration.md, .csv, .png compare them")
    xp.add_argument("--vary", metavar="KEY=V1,V2,...", default=None,
                    help="one setting at several values (e.g. robot.body_width_m=0.2,0.4,0.8): one experiment "
                         "each in OUT/KEY=VALUE/, both navigators, and OUT/varied.md, .csv, .png set the paper's "
                         "claims (success, the gap, the vote's share, travel with exploration) side by side")
    xp.add_argument("--jobs", type=int, default=2,
                    help="runs at a time: the worker processes of the local cluster (or the zenoh runs)")
    xp.add_argument("--cluster", metavar="ADDRESS", default=None,
                    help="run on the Dask cluster whose scheduler is at ADDRESS (tcp://HOST:8786) instead of a "
                         "local one of --jobs workers; see README, 'Experiments on a cluster'")
    xp.add_argument("--seed", type=int, default=0, help="repetition r runs with seed + r")
    xp.add_argument("--out", required=True, help="folder for runs/*.json, tables.md and CSV")
    xp.add_argument("--transport", choices=["local", "zenoh"], default="local",
                    help="local: the cores in worker processes (default); zenoh: each run the five services")
    xp.add_argument("--rrd", action="store_true", help="also keep each run's Rerun recording (runs/NAME.rrd; large)")
    xp.add_argument("--png", action="store_true", help="also draw each run (runs/NAME.png: walls, skeleton, "
                                                       "exploration and travel, each target reached or failed); "
                                                       "tables.md links the runs that reached fewest")

    rp = c.command("report", cmd_report, "rebuild an experiment's tables from its run files")
    rp.add_argument("out")

    bs = c.bench("score", cmd_bench_score, "score an experiment's runs again: peak memory, time, changed figures")
    bs.add_argument("out", help="an experiment's folder (experiment.json, runs/)")
    bs.add_argument("--cache", action="store_true", help="take the body space from the cache (computed once)")
