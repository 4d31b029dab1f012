"""`semaforr world list|show|info|reach|targets`."""

from __future__ import annotations

import json
import sys


def _config_and_world(args):
    """The command's config, and the world of `args.world` with its body and start (--start)."""
    from shared.config import load_config

    from . import load_world

    cfg = load_config(args.config, args.set, args.profile)
    return cfg, load_world(args.world, cfg.robot.radius_m, cfg.sim.start)


def _world(args):
    return _config_and_world(args)[1]


def cmd_world_list(args) -> int:
    from . import DEFAULT_WORLD, builtin_names

    for name in builtin_names():
        print(name + ("  (default)" if name == DEFAULT_WORLD else ""))
    return 0


def cmd_world_show(args) -> int:
    from .render import render_png

    render_png(_world(args), args.png)
    print(f"wrote {args.png}")
    return 0


def cmd_world_info(args) -> int:
    from .render import world_info

    from shared.logging import print_figures

    print_figures(world_info(_world(args)), args.json, width=14)
    return 0


def cmd_world_reach(args) -> int:
    from .reach import body_space, reachable

    cfg, world = _config_and_world(args)
    space = body_space(world, cfg.robot.radius_m, args.resolution)
    within = cfg.navigation.reached_within_m if args.within is None else args.within
    lists = {name: reachable(space, pts, within) for name, pts in world.targets.items()}
    out = {"world": world.name, "body_width_m": cfg.robot.body_width_m, "resolution_m": args.resolution,
           "within_m": within, "entries": sum(len(v) for v in lists.values()),
           "reachable": sum(sum(v) for v in lists.values()),
           "per_list": {k: {"entries": len(v), "reachable": sum(v),
                            "unreachable": [list(world.targets[k][i]) for i, ok in enumerate(v) if not ok]}
                        for k, v in lists.items()}}
    print(json.dumps(out, indent=2))
    return 0


def cmd_world_targets(args) -> int:
    from .reach import body_space
    from .targets import TargetsError, draw_targets, write_target_files

    cfg, world = _config_and_world(args)
    space = body_space(world, cfg.robot.radius_m, args.resolution)
    try:
        lists = draw_targets(space, (world.start.x, world.start.y), args.lists, args.count, args.seed,
                             args.min_gap, args.start_gap)
    except TargetsError as exc:
        print(f"semaforr world targets: {args.world}: {exc}", file=sys.stderr)
        return 2
    for path in write_target_files(world, lists, args.out, args.seed, cfg.robot.body_width_m):
        print(f"wrote {path}")
    return 0


def add_commands(c) -> None:
    world = c.command("world", None, "list, draw and describe worlds")
    wsub = world.add_subparsers(dest="world_command", required=True)
    c.command("list", cmd_world_list, "the built-in worlds", under=wsub)
    ws = c.command("show", cmd_world_show, "draw a world with its start and targets", under=wsub)
    ws.add_argument("world")
    ws.add_argument("--png", required=True)
    wi = c.command("info", cmd_world_info, "size, segments and free area", under=wsub)
    wi.add_argument("world")
    wi.add_argument("--json", action="store_true")
    wr = c.command("reach", cmd_world_reach, "which targets the body can reach at all (true map)", under=wsub)
    wr.add_argument("world")
    wr.add_argument("--within", type=float, default=None, help="reach rule, metres (default navigation.reached_within_m)")
    wr.add_argument("--resolution", type=float, default=0.02)
    wt = c.command("targets", cmd_world_targets,
                   "draw seeded target lists for a world that has none (uniform over where the body can go)",
                   under=wsub)
    wt.add_argument("world")
    wt.add_argument("--out", required=True, help="folder for targets-1.conf, targets-2.conf, ...")
    wt.add_argument("--lists", type=int, default=5)
    wt.add_argument("--count", type=int, default=40, help="targets in each list")
    wt.add_argument("--seed", type=int, default=0)
    wt.add_argument("--min-gap", type=float, default=1.0, help="metres between two targets of a list")
    wt.add_argument("--start-gap", type=float, default=2.0, help="metres from the start to any target")
    wt.add_argument("--resolution", type=float, default=0.02, help="grid of the body's free space, metres")
