"""The commands of the whole system: `semaforr up`, `router`, `config`, and the benchmarks that
start every service (`bench all`, `bench faults`, `bench fuzz`)."""

from __future__ import annotations

import json
import logging
import signal
import sys
import tempfile
import time
import uuid
from pathlib import Path

from services import console


def cmd_up(args) -> int:
    """The main job: the five services as separate processes over Zenoh on loopback.

    The simulator, the HLC explorer, the skeleton planner, the advisors and the arbiter each
    run as their own process. The explorer drives the simulator through 20 simulated minutes
    of exploration (or `--minutes`); the arbiter then takes the final skeleton and runs a task
    of targets (`--targets`, default the world's first list), asking the planner for plans and
    the advisors for their rulings and comments at every step. The services' recordings
    (world, robot, scans, passage grid, skeleton, plans, the arbiter's votes) are merged into
    one `.rrd` with `rerun rrd merge`.
    """
    from services import launch
    from shared.logging import merge_rrd
    from worlds import load_world, task_targets

    t0 = time.perf_counter()
    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    targets = args.targets or next(iter(world.targets), "")
    if not targets:
        print(f"semaforr: error: {world.name} has no target lists; pass --targets FILE", file=sys.stderr)
        return 2
    minutes = ["--set", f"explorer.minutes={args.minutes}"] if args.minutes is not None else []
    out = Path(tempfile.mkdtemp(prefix="semaforr-up-"))
    # a ROS 2 bag is made from the run's bus recording: without --record, one kept beside the parts
    record = args.record or (str(out / "run.mcap") if args.ros2_bag else "")
    plan = launch.Plan(args.world, targets, args.run or f"up-{uuid.uuid4().hex[:8]}",
                       config_args=console.config_args(args) + minutes, seed=args.seed, rrd=True, record=record,
                       png=args.png, out=out, placement=args.placement)
    if args.listen:
        plan.endpoint = args.listen
    web = console.WebViewer() if args.serve_web else None
    if web is not None:
        plan.rerun_connect = web.proxy
        console.say(f"watch it live: {web.page}")
    rrd = str(Path(args.rrd).resolve())
    n_targets = len(task_targets(world, targets, cfg.navigation))
    # this process watches the services' tokens only to start them in order; the explorer leaving
    # when exploration ends is no news to a person (a failed run raises with the service's output)
    logging.getLogger("semaforr.bus").setLevel(logging.ERROR)
    try:
        result = launch.run_system(plan, timeout_s=args.timeout, watch=lambda system: console.RunProgress(
            system.session, plan.run_id, cfg.explorer.minutes, n_targets).close)
    finally:
        if web is not None:  # the browser keeps what it was sent
            web.close()
    merge_rrd(plan.out, rrd)
    files = [args.rrd, args.png]
    if args.ros2_bag:
        from services.recorder.to_ros2 import recording_to_ros2

        recording_to_ros2(record, args.ros2_bag, cfg, world)
        files.append(args.ros2_bag)
    if args.record:
        files.append(args.record)
    result["targets"], result["rrd"] = targets, rrd
    written = console.write_json(result, args.json)
    if not written:
        print(f"open the recording with: rerun {rrd}")
        return 0
    console.summary(f"semaforr up: {world.name}, {targets}, seed {args.seed}, five services over Zenoh",
                    [*console.task_rows(result), ("wall time", f"{time.perf_counter() - t0:.1f} s")],
                    [*files, written])
    return 0


def cmd_router(args) -> int:
    from shared import bus

    cfg = console.config_of(args)
    cfg.bus.mode = "router"
    cfg.bus.listen = [args.listen]
    cfg.bus.connect = []
    if args.security:  # users, TLS and access control from a security file (docs/SECURITY.md)
        import zenoh

        from shared.security import load_security, router_config
        session = zenoh.open(zenoh.Config.from_json5(json.dumps(router_config(load_security(args.security),
                                                                              args.listen))))
    else:
        session = bus.open_session(cfg.bus)
    print(f"router listening on {args.listen}", flush=True)
    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    signal.signal(signal.SIGINT, lambda *_: stop.update(now=True))
    while not stop["now"]:
        time.sleep(0.2)
    session.close()
    return 0


def cmd_config(args) -> int:
    from shared.config import describe

    for key, value, text in describe(console.config_of(args)):
        print(f"{key} = {value!r}\n    {text}")
    return 0


def cmd_bench_all(args) -> int:
    """Every micro-figure in one table (laser, exploration, plan, decision, Zenoh, memory)."""
    from services.launch import child_env
    from worlds import load_world

    from .bench_all import bench_all, table

    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    out = bench_all(args.world, args.targets or next(iter(world.targets), ""), cfg, seed=args.seed,
                    zenoh=not args.no_zenoh, progress=console.say, env=child_env(),
                    config_args=console.config_args(args))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    print(table(out))
    return 0


def cmd_bench_faults(args) -> int:
    """Each service killed mid-run and restarted; the simulator killed for good (figures on the bus)."""
    from .faults import bench_faults, table

    only = [n.strip() for n in args.only.split(",") if n.strip()] if args.only else None
    out = bench_faults(args.world, args.targets, args.minutes, progress=console.say,
                       explorer_at=args.explorer_at, travel_at=args.travel_at,
                       **({"services": [n for n in only if n != "simulator"], "simulator": "simulator" in only}
                          if only else {}))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    print(table(out))
    return 0


def cmd_bench_fuzz(args) -> int:
    """Garbage at every service's keys (then a valid run), and mutated files at the three importers."""
    from worlds.fuzz import fuzz_importers

    from .fuzz_bus import fuzz_system, table

    out = {"bus": fuzz_system(args.inputs, args.seed, progress=console.say)}
    print(table(out["bus"]))
    if not args.no_worlds:
        console.say("mutated world files at the three importers ...")
        with tempfile.TemporaryDirectory() as work:
            out["worlds"] = fuzz_importers(args.world_inputs, args.seed, Path(work))
        print()
        print(json.dumps(out["worlds"], indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    bad = [s for s, r in out["bus"]["services"].items() if not r["alive"]]
    return 1 if bad or out["bus"]["valid_run"]["arbiter_exit"] != 0 else 0


def add_commands(c) -> None:
    from worlds import DEFAULT_WORLD

    up = c.command("up", cmd_up, "the main job: all five services as processes, explore then a task")
    up.add_argument("--world", default=DEFAULT_WORLD)
    up.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    up.add_argument("--seed", type=int, default=0)
    up.add_argument("--rrd", default="semaforr-up.rrd")
    up.add_argument("--png", default="semaforr-up.png",
                    help="the run as a picture: walls, skeleton, exploration and travel, each target reached "
                         "(green) or failed (red); '' for none")
    up.add_argument("--run", default="", help="run id (default: a fresh one)")
    up.add_argument("--listen", default="", help="endpoint for the simulator (default: a free loopback port)")
    console.add_placement(up)
    up.add_argument("--targets", default="", help="a target list of the world or a target file (default: its first)")
    up.add_argument("--json", default="semaforr-up.json", help="write the run's JSON here (`-`: on stdout, as before)")
    up.add_argument("--timeout", type=float, default=1800.0, help="seconds to wait for the task to finish")
    up.add_argument("--record", default="", help="also record every sample on the bus to this MCAP file")
    up.add_argument("--serve-web", action="store_true",
                    help="serve Rerun's web viewer on loopback and stream the run to it live (a headless machine)")
    up.add_argument("--ros2-bag", default="", help="also write the run as a ROS 2 bag (MCAP, CDR; Foxglove, ros2 bag)")

    router = c.command("router", cmd_router, "a Zenoh router in Python (for compose and tests)")
    router.add_argument("--listen", default="tcp/0.0.0.0:7447")
    router.add_argument("--security", default="", help="security YAML: users, TLS, access control (docs/SECURITY.md)")

    c.command("config", cmd_config, "print every parameter with its doc")

    ba = c.bench("all", cmd_bench_all, "every micro-figure in one table")
    ba.add_argument("world")
    ba.add_argument("--targets", default="", help="a target list or file (default: the world's first list)")
    ba.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    ba.add_argument("--seed", type=int, default=0)
    ba.add_argument("--no-zenoh", action="store_true", help="skip the run over Zenoh")
    ba.add_argument("--json", default="", help="also write the figures as JSON here")

    bf = c.bench("faults", cmd_bench_faults,
                 "kill each service mid-run and restart it: time to notice, to recover, and the run")
    bf.add_argument("world", nargs="?", default="small-office")
    bf.add_argument("--targets", default="task-1")
    bf.add_argument("--minutes", type=float, default=2.0, help="simulated minutes of exploration")
    bf.add_argument("--explorer-at", type=int, default=40, help="kill the explorer at this step")
    bf.add_argument("--travel-at", type=int, default=30, help="kill the others this many steps into the travel")
    bf.add_argument("--only", default="", help="comma-separated: explorer, planner, advisors, arbiter, simulator")
    bf.add_argument("--json", default="")

    bz = c.bench("fuzz", cmd_bench_fuzz,
                 "garbage at every service's keys, then a valid run; mutated files at the importers")
    bz.add_argument("--inputs", type=int, default=200, help="garbage payloads per key")
    bz.add_argument("--world-inputs", type=int, default=300, help="mutated files per world format")
    bz.add_argument("--seed", type=int, default=0)
    bz.add_argument("--no-worlds", action="store_true", help="skip the world importers")
    bz.add_argument("--json", default="")
