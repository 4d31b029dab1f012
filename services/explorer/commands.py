"""`semaforr explore`, `semaforr explorer` and `semaforr bench explore`."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import uuid
from pathlib import Path

from services import console

BULKY = ("passage_cells", "obstructed_cells", "regions", "edges", "passage_log")  # in the JSON file, not on screen


def cmd_explore(args) -> int:
    """HLC on a world, in one process or with the simulator as its own process over Zenoh."""
    from services import launch
    from services.simulator.client import LocalSim
    from services.simulator.core import Simulator
    from shared.logging import Recording
    from worlds import load_world
    from worlds.native import load_areas

    from .figures import exploration_png
    from .node import ExplorerNode
    from .run import grid_digest, result_json, run_exploration

    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    areas = load_areas(args.truth) if args.truth else None
    run_id = args.run or f"explore-{uuid.uuid4().hex[:8]}"
    rec = Recording(run_id, rrd_path=args.rrd or "", connect_url=args.rerun_connect or "",
                    batch_views=cfg.log.batch_views)
    rec.walls(world.segments)
    sensed = observed = None
    if args.map:
        if args.transport != "local":
            print("semaforr: error: --map needs --transport local (or record a run and use `semaforr map save`)",
                  file=sys.stderr)
            return 2
        from services.recorder.to_map import sensed_map

        sensed = sensed_map(world.bounds)
    if args.transport == "local":
        sim = LocalSim(Simulator(world, cfg), run_id)
        if sensed is not None:
            sim = observed = _Observed(sim, sensed)
        try:
            core, last, wall = run_exploration(sim, cfg, run_id, seed=args.seed, recording=rec)
        finally:
            rec.close()
    else:  # the simulator as its own process; this process is the explorer node
        plan = launch.Plan(args.world, run_id=run_id, config_args=console.config_args(args))
        system = launch.System(plan, names=("simulator",))
        node = None
        try:
            system.start()
            cfg.bus.mode, cfg.bus.listen, cfg.bus.connect = "peer", [], [plan.endpoint]
            node = ExplorerNode(cfg, run_id, rec, seed=args.seed).start()
            core, last, wall = node.explore()
        finally:
            if node is not None:
                node.close()
            system.close()
            rec.close()
    result = {"run_id": run_id, "transport": args.transport, "seed": args.seed, "minutes": cfg.explorer.minutes,
              **result_json(world, core, last, wall, areas), "grid_sha256": grid_digest(core.grid)}
    if args.png:
        exploration_png(world, core.grid, core.skeleton, core.path, args.png)
    maps = []
    if sensed is not None:
        from services.recorder.to_map import save_map_files

        from .export import SkeletonEdge, SkeletonNode

        sk = core.skeleton
        nodes = [SkeletonNode(r.x, r.y, r.radius, r.passage) for r in sk.regions]
        edges = [SkeletonEdge(e.a, e.b, e.distance, tuple(e.endpoint_a), tuple(e.endpoint_b))
                 for e in sk.edges.values()]
        maps = save_map_files(args.map, sensed, observed.start, (nodes, edges))
    written = console.write_json(result, args.json, drop=BULKY)
    if written:
        rows = [("decisions", f"{result['decisions']} in {result['sim_time_s'] / 60:.1f} sim min, "
                              f"{result['distance_m']:.1f} m"),
                ("passages", str(result["passages"])),
                ("skeleton", f"{result['skeleton']['vertices']} regions, {result['skeleton']['edges']} edges"),
                ("coverage", f"{result['coverage']:.3f}"),
                *([("hallways", f"{result['hallway_coverage']:.3f} of their length")]
                  if result.get("hallway_coverage") is not None else []),
                ("wall time", f"{result['wall_time_s']:.1f} s")]
        console.summary(f"semaforr explore: {world.name}, seed {args.seed} ({args.transport})", rows,
                        [args.rrd, args.png, *maps, written])
    return 0


class _Observed:
    """A simulator client whose every view also goes into a sensed map (`explore --map`)."""

    def __init__(self, sim, sensed):
        self.sim, self.sensed = sim, sensed
        self.start: tuple[float, float, float] | None = None  # the first view's pose

    def info(self):
        return self.sim.info()

    def _seen(self, v):
        if self.start is None:
            self.start = (v.pose.x, v.pose.y, v.pose.theta)
        self.sensed.observe(v)
        return v

    def reset(self, *a, **k):
        return self._seen(self.sim.reset(*a, **k))

    def act(self, step, action):
        return self._seen(self.sim.act(step, action))


def cmd_explorer(args) -> int:
    """The explorer node alone: drive a running simulator, publish the skeleton, keep serving it."""
    from shared import bus
    from shared.logging import Recording, kept_path

    from services.simulator.client import SimRefused

    from .node import ExplorerNode

    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    console.client_bus(cfg, args)
    rec = Recording(args.run, rrd_path=kept_path(args.rrd) if args.resume else args.rrd,
                    connect_url=args.rerun_connect or "", batch_views=cfg.log.batch_views)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    node = ExplorerNode(cfg, args.run, rec, seed=args.seed, follow=args.follow, resume=args.resume,
                        wait_for=tuple(n.strip() for n in (args.wait_for or "").split(",") if n.strip()),
                        wait_s=args.wait)
    try:
        node.start()
        try:
            core, last, wall = node.explore()
        except (bus.ServiceGone, SimRefused) as exc:  # a simulator or robot that cannot go on: one line
            console.error("explorer", exc)
            return 3
        summary = node.summary(core, last, wall)
        if args.json:
            Path(args.json).write_text(json.dumps(summary, indent=1))
        print(json.dumps(summary), flush=True)
        if not args.exit:
            stop.wait()  # keep answering snapshot requests (the planner asks later)
    finally:
        node.close()
        rec.close()
    return 0


def cmd_bench_explore(args) -> int:
    from .bench import bench_explore

    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    seeds = list(range(args.seeds))
    generate = [int(v) for v in args.generate.split(",")] if args.generate else None
    options = json.loads(args.generate_options) if args.generate_options else None
    result = bench_explore(args.world, cfg, seeds, truth=args.truth, generate=generate,
                           progress=console.say, generate_options=options)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    print(json.dumps({"mean": result["mean"], "min": result["min"], "runs": len(result["runs"]),
                      "noise": result["noise"]}, indent=2))
    return 0


def add_commands(c) -> None:
    ex = c.command("explore", cmd_explore, "HLC exploration of a world: JSON, PNG, .rrd")
    ex.add_argument("world")
    ex.add_argument("--minutes", type=float, default=None, help="simulated minutes (default: explorer.minutes, 20)")
    ex.add_argument("--seed", type=int, default=0)
    ex.add_argument("--json", default="semaforr-explore.json", help="write the result here (`-`: on stdout)")
    ex.add_argument("--png", default="", help="draw passages, obstructed cells and the skeleton here")
    ex.add_argument("--rrd", default="", help="write a Rerun recording here")
    ex.add_argument("--map", default="", help="also save the sensed map and the skeleton: PREFIX.yaml + .pgm "
                                              "(map_server), PREFIX-route.geojson (Nav2), PREFIX-skeleton.graphml")
    ex.add_argument("--rerun-connect", default="", help="stream to a Rerun viewer at this URL instead")
    ex.add_argument("--transport", choices=["local", "zenoh"], default="local",
                    help="local: simulator and explorer cores in this process; zenoh: the simulator as its own "
                         "process, driven over Zenoh")
    ex.add_argument("--truth", default="", help="YAML with `areas` (hallway rectangles) to score a real floor by")
    ex.add_argument("--run", default="", help="run id (default: a fresh one)")

    exn = c.service("explorer", cmd_explorer, "run the explorer node against a running simulator")
    exn.add_argument("--minutes", type=float,
                     default=float(os.environ["SEMAFORR_MINUTES"]) if os.environ.get("SEMAFORR_MINUTES") else None,
                     help="simulated minutes of exploration (env SEMAFORR_MINUTES; default explorer.minutes)")
    exn.add_argument("--seed", type=int, default=0)
    exn.add_argument("--json", default="", help="write a summary here when exploration ends")
    exn.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the simulator to appear")
    exn.add_argument("--exit", action="store_true", help="exit when exploration ends instead of serving the skeleton")
    exn.add_argument("--resume", action="store_true", default=bool(os.environ.get("SEMAFORR_RESUME")),
                     help="if the simulator's episode has begun (this explorer restarted), rebuild from its views "
                          "and go on exploring instead of resetting (env SEMAFORR_RESUME)")
    exn.add_argument("--follow", action="store_true",
                     help="do not drive: rebuild the passage grid and skeleton from the views on sim/view (a replay "
                          "or someone else's run) and publish the skeleton versions as the live explorer did")
    exn.add_argument("--wait-for", default=os.environ.get("SEMAFORR_WAIT_FOR", ""),
                     help="comma-separated services (e.g. advisors,arbiter) whose liveliness to wait for, here "
                          "and at the simulator (sim/seen), before the first action: they learn from every view "
                          "(env SEMAFORR_WAIT_FOR)")

    be = c.bench("explore", cmd_bench_explore, "exploration figures over seeds (seed = start heading)")
    be.add_argument("world", nargs="*", help="worlds (built-in names or paths)")
    be.add_argument("--seeds", type=int, default=5)
    be.add_argument("--minutes", type=float, default=None)
    be.add_argument("--truth", default="", help="hallway labels (YAML `areas`) for the given world(s)")
    be.add_argument("--generate", default="", help="also explore generated floors with these seeds, e.g. 100,101")
    be.add_argument("--generate-options", default="", help='generator options as JSON, e.g. '
                    '\'{"hall_width_m": [2.6, 3.0], "large_rooms": 4}\' (see worlds.generator.OfficeOptions); '
                    '\'{"kind": "open-plan"}\' for open-plan floors (worlds.generator.generate_open_plan)')
    be.add_argument("--json", default="")
