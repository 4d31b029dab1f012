"""`semaforr arbiter`, `semaforr run` and `semaforr bench decide`."""

from __future__ import annotations

import json
import os
import shutil
import uuid
from pathlib import Path

import numpy as np

from services import console


def cmd_arbiter(args) -> int:
    """The arbiter node alone: wait for the explorer's final skeleton (or reset, with --ablation),
    then run the task against the running services; write the run's JSON."""
    from shared import bus
    from shared.logging import Recording, kept_path
    from worlds import load_world, task_targets

    from services.simulator.client import SimRefused

    from .journal import JournalError
    from .node import ArbiterNode

    cfg = console.config_of(args)
    console.client_bus(cfg, args)
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    targets = task_targets(world, args.targets or next(iter(world.targets), ""), cfg.navigation)
    rec = Recording(args.run, rrd_path=kept_path(args.rrd) if args.resume else args.rrd,
                    connect_url=args.rerun_connect or "", batch_views=cfg.log.batch_views)
    rec.walls(world.segments)
    rec.targets(world.targets)
    bar = console.TargetBar(len(targets))
    journal = args.journal or (f"{args.json}.journal" if args.json else "")
    node = ArbiterNode(cfg, args.run, world, targets, seed=args.seed, ablation=args.ablation, recording=rec,
                       progress=bar, journal=journal, resume=args.resume)
    try:
        node.start()
        result = node.run(wait_s=args.wait)
    except (bus.ServiceGone, SimRefused) as exc:  # a simulator or robot that cannot go on: one line
        console.error("arbiter", exc)
        return 3
    except JournalError as exc:
        console.error("arbiter", exc)
        return 2
    finally:
        node.close()
        rec.close()
        bar.close()
    result["profile"] = args.profile or "default"
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    if args.png and node.nav is not None:
        from .figure import run_png

        run_png(world, node.nav, node.explored_positions, result, args.png)
    console.print_json(result, indent=None)
    return 0


def cmd_run(args) -> int:
    from worlds import load_world, task_targets

    cfg = console.config_of(args, ("--explore-minutes", "explorer.minutes", args.explore_minutes))
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    targets = task_targets(world, args.targets, cfg.navigation)
    web = console.WebViewer() if args.serve_web else None
    if web is not None:
        console.say(f"watch it live: {web.page}")
    try:
        result = _run(args, cfg, world, targets, web.proxy if web is not None else "")
    finally:
        if web is not None:  # the browser keeps what it was sent
            web.close()
    result["profile"] = args.profile or "default"
    if args.reach:
        from services.experiment.spl import score_run

        # the physical ceiling: which targets the round body can reach at all on the true map
        # (evaluation only; the robot never sees it), success over those, and SPL
        score_run(result, console.geodesics(cfg, world))
    written = console.write_json(result, args.json)
    if written:
        console.summary(f"semaforr run: {world.name}, {args.targets}, seed {args.seed}, "
                        f"{'SemaFORR-A' if args.ablation else 'SemaFORR'} ({args.transport})",
                        [*console.task_rows(result), ("wall time", f"{result['wall_time_s']:.1f} s")],
                        [args.rrd, args.record, args.png, written])
    return 0


def _run(args, cfg, world, targets, live: str) -> dict:
    """The run in either wiring; `live`: a Rerun proxy every recording also streams to."""
    from .run import run_task

    if args.transport == "zenoh":
        from services import launch
        from shared.logging import merge_rrd

        plan = launch.Plan(args.world, args.targets, args.run or f"run-{uuid.uuid4().hex[:8]}",
                           config_args=console.config_args(args) + _minutes(args.explore_minutes),
                           seed=args.seed, ablation=args.ablation, rrd=bool(args.rrd or live), record=args.record,
                           explorer_json=args.explorer_json, png=args.png, rerun_connect=live,
                           placement=args.placement)
        if args.listen:
            plan.endpoint = args.listen
        result = launch.run_system(plan)
        if args.rrd:
            merge_rrd(plan.out, str(Path(args.rrd).resolve()))
        shutil.rmtree(plan.out, ignore_errors=True)  # the services' parts, in a folder of its own: all merged or read
        return result
    from shared.logging import Recording

    bar = console.TargetBar(len(targets))
    rec = (Recording(args.run or "run", rrd_path=args.rrd, connect_url=live, batch_views=cfg.log.batch_views)
           if args.rrd or live else None)
    if rec is not None:
        rec.walls(world.segments)
        rec.targets(world.targets)
    try:
        return run_task(world, cfg, targets, seed=args.seed, ablation=args.ablation, progress=bar, recording=rec,
                        png=args.png)
    finally:
        bar.close()
        if rec is not None:
            rec.close()


def _minutes(minutes: float | None) -> list[str]:
    """The exploration's length, for every service of a run (the journals' config digest sees it)."""
    return ["--set", f"explorer.minutes={minutes}"] if minutes is not None else []


def cmd_bench_decide(args) -> int:
    """Decisions (advisors + arbiter) and a whole run, in one process and (with --zenoh) over Zenoh.
    With --repeats N the two wirings run N times, alternating, and the pair whose wall-time ratio
    is the median is the one reported (a machine whose speed drifts moves both halves of a pair
    alike, not one): every pair's figures are listed under `pairs`. The in-process runs repeat
    one trajectory, decision for decision, so with N >= 2 `decision_ms_steady` is the median over
    decisions of each decision's fastest run: what the code costs, with the moments the machine
    was slowed (a virtual machine's neighbours, another process) left out."""
    from services import launch
    from worlds import load_world, task_targets

    from .run import run_task

    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    spec = args.targets or next(iter(world.targets), "")
    keep = ("targets_total", "targets_reached", "wall_time_s", "decision_ms", "planning_time_s", "trajectory_sha256")
    pairs, times = [], []
    for _ in range(max(1, args.repeats)):
        times.append([])
        local = run_task(world, cfg, task_targets(world, spec, cfg.navigation), seed=args.seed, decision_s=times[-1])
        pair = {"local": {k: local[k] for k in keep}}
        if args.zenoh:
            remote = launch.run_system(launch.Plan(args.world, spec, f"bench-{uuid.uuid4().hex[:8]}",
                                                   config_args=console.config_args(args) + _minutes(args.minutes),
                                                   seed=args.seed, placement=args.placement), keep=False)
            pair["zenoh"] = {k: remote[k] for k in keep}
            pair["same_trajectory"] = remote["trajectory_sha256"] == local["trajectory_sha256"]
            pair["zenoh_overhead_ms_per_decision"] = {
                "median": round(remote["decision_ms"]["median"] - local["decision_ms"]["median"], 3),
                "p95": round(remote["decision_ms"]["p95"] - local["decision_ms"]["p95"], 3)}
            pair["zenoh_wall_ratio"] = round(remote["wall_time_s"] / max(local["wall_time_s"], 1e-9), 3)
        pairs.append(pair)
    order = sorted(range(len(pairs)), key=lambda i: pairs[i].get("zenoh_wall_ratio", pairs[i]["local"]["wall_time_s"]))
    out = {"world": world.name, "targets": spec, **pairs[order[(len(order) - 1) // 2]]}
    if len(pairs) > 1:
        out["same_trajectory_every_pair"] = all(p.get("same_trajectory", True) for p in pairs) and len(
            {p["local"]["trajectory_sha256"] for p in pairs}) == 1
        out["pairs"] = [{"local_wall_s": p["local"]["wall_time_s"],
                         "local_decision_median_ms": p["local"]["decision_ms"]["median"],
                         **({"zenoh_wall_s": p["zenoh"]["wall_time_s"], "zenoh_wall_ratio": p["zenoh_wall_ratio"],
                             "zenoh_overhead_median_ms": p["zenoh_overhead_ms_per_decision"]["median"]}
                            if "zenoh" in p else {})} for p in pairs]
        if len({p["local"]["trajectory_sha256"] for p in pairs}) == 1:
            fastest = np.min(np.array(times), axis=0) * 1e3
            out["decision_ms_steady"] = {"median": round(float(np.median(fastest)), 3),
                                         "p95": round(float(np.percentile(fastest, 95)), 3), "runs": len(times),
                                         "n": len(fastest)}
    print(json.dumps(out, indent=2))
    return 0


def add_commands(c) -> None:
    from worlds import DEFAULT_WORLD

    arb = c.service("arbiter", cmd_arbiter, "run the arbiter node: a task of targets against the running services")
    arb.add_argument("world", nargs="?", default=os.environ.get("SEMAFORR_WORLD", DEFAULT_WORLD),
                     help="the world (its target lists, and scoring coverage; never used to decide; env SEMAFORR_WORLD)")
    arb.add_argument("--targets", default=os.environ.get("SEMAFORR_TARGETS", ""),
                     help="a target list of the world or a target file (default: its first list; env SEMAFORR_TARGETS)")
    arb.add_argument("--ablation", action="store_true", help="SemaFORR-A: no explorer; reset the simulator itself")
    arb.add_argument("--seed", type=int, default=0)
    arb.add_argument("--json", default="", help="write the run's JSON here")
    arb.add_argument("--png", default="", help="draw the run here: walls, skeleton, exploration and travel, each "
                                               "target reached (green) or failed (red)")
    arb.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the other services")
    arb.add_argument("--journal", default=os.environ.get("SEMAFORR_JOURNAL", ""),
                     help="write the task's position here as it goes (default: the --json path + .journal; env "
                          "SEMAFORR_JOURNAL)")
    arb.add_argument("--resume", action="store_true", default=bool(os.environ.get("SEMAFORR_RESUME")),
                     help="take up this run's task from its journal if travel had begun (a restarted arbiter; env "
                          "SEMAFORR_RESUME)")

    rn = c.command("run", cmd_run, "explore, then a task of targets (in one process or five)")
    rn.add_argument("world")
    rn.add_argument("--targets", required=True, help="a target list of the world (e.g. task-1) or a target file")
    rn.add_argument("--explore-minutes", type=float, default=None)
    rn.add_argument("--ablation", action="store_true", help="SemaFORR-A: no exploration, the model from travel only")
    rn.add_argument("--seed", type=int, default=0)
    rn.add_argument("--transport", choices=["local", "zenoh"], default="local",
                    help="local: every core in this process; zenoh: the five services as processes over Zenoh")
    rn.add_argument("--json", default="semaforr-run.json", help="write the run's JSON here (`-`: on stdout)")
    rn.add_argument("--rrd", default="", help="write a Rerun recording of the travel here (zenoh: merged from "
                                              "every service, exploration included)")
    rn.add_argument("--png", default="", help="draw the run here: walls, skeleton, exploration and travel, each "
                                              "target reached (green) or failed (red)")
    rn.add_argument("--reach", action="store_true",
                    help="also mark each target reachable or not for the body on the true map (2 cm; ~15 s on "
                         "GCWorld) and give success over the reachable ones")
    rn.add_argument("--serve-web", action="store_true",
                    help="serve Rerun's web viewer on loopback and stream the run to it live")
    rn.add_argument("--run", default="", help="run id (default: a fresh one)")
    rn.add_argument("--listen", default="", help="endpoint for the simulator (default: a free loopback port)")
    console.add_placement(rn)
    rn.add_argument("--record", default="", help="record every sample on the bus to this MCAP file (zenoh transport)")
    rn.add_argument("--explorer-json", default="", help="the explorer's summary (passage grid digest, skeleton) here "
                                                       "(zenoh transport)")

    bd = c.bench("decide", cmd_bench_decide,
                 "decision time (advisors + arbiter) and a whole run's wall time; --zenoh: both wirings")
    bd.add_argument("world")
    bd.add_argument("--targets", default="", help="a target list or file (default: the world's first list)")
    bd.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    bd.add_argument("--seed", type=int, default=0)
    bd.add_argument("--zenoh", action="store_true", help="also run the five services over Zenoh and compare")
    bd.add_argument("--repeats", type=int, default=1,
                    help="run the wirings this many times, alternating; report the pair of median wall-time ratio "
                         "and list every pair (a machine whose speed drifts); from 2, also decision_ms_steady: the "
                         "median over decisions of each one's fastest in-process run")
    console.add_placement(bd)
