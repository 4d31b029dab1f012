"""`semaforr planner`, `semaforr explain` and `semaforr bench plan`."""

from __future__ import annotations

import json
import sys

from services import console


def cmd_planner(args) -> int:
    from .node import PlannerNode

    cfg = console.config_of(args)
    console.client_bus(cfg, args)
    return console.serve(PlannerNode(cfg, args.run), f"planner ready: run {args.run}",
                         args.run if args.until_result else "")


def cmd_explain(args) -> int:
    """Explore, plan from --from to --to on the skeleton, and say the plan as directions."""
    from services.explorer.core import skeleton_message
    from services.explorer.run import run_exploration
    from services.simulator.client import LocalSim
    from services.simulator.core import Simulator
    from worlds import load_world

    from .core import SkeletonPlanner
    from .explain import directions

    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    try:
        start, goal = (tuple(float(v) for v in s.split(",")) for s in (args.from_, args.to))
        if len(start) != 2 or len(goal) != 2:
            raise ValueError
    except ValueError:
        print("semaforr: error: --from and --to take X,Y in metres, e.g. --from 25,35", file=sys.stderr)
        return 2
    core, last, _ = run_exploration(LocalSim(Simulator(world, cfg), "explain"), cfg, "explain", seed=args.seed)
    planner = SkeletonPlanner(cfg.planner)
    planner.update(skeleton_message("explain", core.skeleton, last.step, last.sim_time_s, True, core, last))
    plan = planner.plan(start, goal)
    if plan is None:
        print("No plan: the skeleton does not connect these two points.")
        return 1
    def passage_of(x: float, y: float):
        r = core.skeleton.region_at(x, y, explored=True)
        return r.passage if r is not None else None

    for line in directions([start, *plan.waypoints, goal], None, passage_of):
        print(line)
    return 0


def cmd_bench_plan(args) -> int:
    from .bench import bench_plan

    cfg = console.config_of(args, ("--minutes", "explorer.minutes", args.minutes))
    print(json.dumps(bench_plan(args.world, cfg, queries=args.queries, seed=args.seed), indent=2))
    return 0


def add_commands(c) -> None:
    c.service("planner", cmd_planner, "run the skeleton planner node (plans on the newest skeleton)", until_result=True)

    xe = c.command("explain", cmd_explain, "after exploring, a plan said as directions")
    xe.add_argument("world")
    xe.add_argument("--from", dest="from_", required=True, help="X,Y in metres")
    xe.add_argument("--to", required=True, help="X,Y in metres")
    xe.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    xe.add_argument("--seed", type=int, default=0)

    bp = c.bench("plan", cmd_bench_plan, "skeleton plans vs the grid baseline, after exploring")
    bp.add_argument("world")
    bp.add_argument("--queries", type=int, default=40)
    bp.add_argument("--minutes", type=float, default=None)
    bp.add_argument("--seed", type=int, default=0)
