"""`semaforr record`, `semaforr replay` and `semaforr rrd`: the commands over recordings."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from services import console


def cmd_record(args) -> int:
    from .node import RecorderNode

    cfg = console.config_of(args)
    console.client_bus(cfg, args)
    node = RecorderNode(cfg, args.run, args.out, until_result=args.until_result)
    code = console.serve(node, f"recorder ready: run {args.run}, writing {args.out}")
    done = {"run_id": args.run, "out": args.out, "samples": node.writer.count}
    if args.ros2_bag:  # from the file just closed: the same conversion as `semaforr rosbag`
        from .to_ros2 import recording_to_ros2

        done["ros2_bag"] = {"out": args.ros2_bag, **recording_to_ros2(args.out, args.ros2_bag, cfg)}
    print(json.dumps(done), flush=True)
    return code


def _names(spec: str) -> set[str] | None:
    names = {n.strip().strip("/") for n in (spec or "").split(",") if n.strip()}
    return names or None


def cmd_replay(args) -> int:
    from shared.bag import bag_info, read_bag

    from .core import ReplayScript
    from .node import ReplayNode

    path = Path(args.file)
    if not path.is_file():
        print(f"semaforr: error: {path}: no such recording", file=sys.stderr)
        return 2
    info = bag_info(path)
    if args.info:
        print(json.dumps(info, indent=2))
        return 0
    run_id = info["run_id"] or args.run
    try:
        script = ReplayScript(list(read_bag(path)), run_id, only=_names(args.only), serve=_names(args.serve) or set())
    except ValueError as exc:
        print(f"semaforr: error: {path}: {exc}", file=sys.stderr)
        return 2
    cfg = console.config_of(args)
    console.bus_flags(cfg, args, serve=True)
    node = ReplayNode(cfg, script, lockstep=args.lockstep, speed=0.0 if args.lockstep else args.speed,
                      wait_for=sorted(_names(args.wait_for) or ()), wait_s=args.wait)
    failed = {"error": ""}

    class Once:  # `serve` runs a node until a signal; a replay also ends when the recording is out
        def start(self):
            node.start()

        def run(self):
            try:
                node.run()
            except TimeoutError as exc:
                failed["error"] = str(exc)

        def stop(self):
            node.stop()

        def close(self):
            node.close()

    console.serve(Once(), f"replay ready: run {run_id}, {len(script.items)} samples to publish"
                  f"{', standing in for ' + ', '.join(sorted(script.serve)) if script.serve else ''}")
    summary = node.summary()
    if failed["error"]:
        summary["error"] = failed["error"]
    print(json.dumps(summary), flush=True)
    return 1 if summary["divergences"] or failed["error"] else 0


def _converted(args, convert, opener: str) -> int:
    """`semaforr rrd` and `semaforr rosbag`: a recording (and the optional --world) through
    `convert(samples, out, config, world) -> counts`."""
    from shared.bag import read_bag

    path = Path(args.file)
    if not path.is_file():
        print(f"semaforr: error: {path}: no such recording", file=sys.stderr)
        return 2
    cfg = console.config_of(args)
    world = None
    if args.world:
        from worlds import load_world

        world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    counts = convert(read_bag(path), args.out, cfg, world)
    print(json.dumps({"out": args.out, **counts}), flush=True)
    print(f"open it with: {opener}")
    return 0


def cmd_rrd(args) -> int:
    from .to_rrd import bag_to_rrd

    return _converted(args, lambda samples, out, cfg, world: bag_to_rrd(samples, out, world), f"rerun {args.out}")


def cmd_rosbag(args) -> int:
    from .to_ros2 import bag_to_ros2

    return _converted(args, lambda samples, out, cfg, world: bag_to_ros2(samples, out, cfg, args.map_every,
                                                                         world=world),
                      f"ros2 bag info {args.out}   (or in Foxglove)")


def cmd_map_save(args) -> int:
    from services.explorer.export import from_result

    from .to_map import map_of_recording, save_map_files

    path = Path(args.source)
    if not path.is_file():
        print(f"semaforr: error: {path}: no such file", file=sys.stderr)
        return 2
    if path.suffix == ".json":  # a run's or an exploration's result: the skeleton, not the views
        try:
            written = save_map_files(args.out, None, None, from_result(json.loads(path.read_text())))
        except (ValueError, KeyError, IndexError, TypeError) as exc:
            print(f"semaforr: error: {path}: {exc}", file=sys.stderr)
            return 2
        console.say("a JSON result holds the skeleton only: the occupancy map is made from the views, "
                    "in a recording (--record) or by `semaforr explore --map`")
    else:
        from shared.bag import read_bag

        bounds = None
        if args.world:
            from worlds import load_world

            bounds = load_world(args.world, console.config_of(args).robot.radius_m, console.config_of(args).sim.start).bounds
        written = map_of_recording(read_bag(path), args.out, args.cell, bounds)
    if not written:
        print(f"semaforr: error: {path}: no views and no skeleton in it", file=sys.stderr)
        return 1
    console.summary(f"semaforr map save: {path}", [], written)
    return 0


def add_commands(c) -> None:
    import os

    rec = c.service("record", cmd_record, "record every sample of a run (semaforr/<run>/**) to an MCAP file")
    rec.add_argument("--out", default=os.environ.get("SEMAFORR_RECORD", "run.mcap"),
                     help="the MCAP file (env SEMAFORR_RECORD)")
    rec.add_argument("--until-result", action="store_true", default=bool(os.environ.get("SEMAFORR_UNTIL_RESULT")),
                     help="stop once the arbiter's result is recorded (env SEMAFORR_UNTIL_RESULT)")
    rec.add_argument("--ros2-bag", default=os.environ.get("SEMAFORR_ROS2_BAG", ""),
                     help="also write the recording as a ROS 2 bag when it ends (env SEMAFORR_ROS2_BAG)")

    rp = c.service("replay", cmd_replay, "publish a recording back on the bus (and stand in for recorded services)")
    rp.add_argument("file", help="an MCAP recording made by `semaforr record`")
    rp.add_argument("--only", default="", help="comma-separated keys to publish, e.g. sim/view,sim/world "
                                              "(default: every recorded sample)")
    rp.add_argument("--speed", type=float, default=1.0, help="pace by the recorded times, X times faster (0: at once)")
    rp.add_argument("--lockstep", action="store_true",
                    help="publish the next view only once every --wait-for service has taken the last one")
    rp.add_argument("--wait-for", default="", help="comma-separated services (explorer, advisors, arbiter) to wait "
                                                  "for before publishing, and to pace --lockstep by")
    rp.add_argument("--serve", default="", help="stand in for these recorded services: sim, planner, advisors "
                                               "(answer their queries from the recording)")
    rp.add_argument("--wait", type=float, default=60.0, help="seconds to wait for a service")
    rp.add_argument("--info", action="store_true", help="print the samples per key and exit")

    rr = c.command("rrd", cmd_rrd, "convert a recording (MCAP) to a Rerun .rrd")
    rr.add_argument("file")
    rr.add_argument("--out", required=True)
    rr.add_argument("--world", default="", help="also draw this world's walls and targets")

    rb = c.command("rosbag", cmd_rosbag, "convert a recording (MCAP, msgpack) to a ROS 2 bag (MCAP, CDR)")
    rb.add_argument("file")
    rb.add_argument("--out", required=True)
    rb.add_argument("--world", default="", help="the world's footprint, when the recording holds no sim/world")
    rb.add_argument("--map-every", type=float, default=10.0, help="simulated seconds between /map and /passages")

    mp = c.command("map", None, "maps out: the sensed map for map_server, the skeleton for Nav2 and networkx")
    msub = mp.add_subparsers(dest="map_command", required=True)
    ms = c.command("save", cmd_map_save, "save the sensed map (PGM + YAML) and the skeleton (GeoJSON, GraphML)",
                   under=msub)
    ms.add_argument("source", help="a recording (semaforr record, up/run --record) or a run's or exploration's JSON")
    ms.add_argument("--out", required=True, help="the files' prefix: PREFIX.yaml, PREFIX.pgm, "
                                                 "PREFIX-route.geojson, PREFIX-skeleton.graphml")
    ms.add_argument("--cell", type=float, default=0.1, help="the occupancy map's resolution (m)")
    ms.add_argument("--world", default="", help="the world's footprint, when the recording holds no sim/world")
