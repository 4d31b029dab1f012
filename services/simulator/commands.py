"""`semaforr simulator`, `semaforr wander` and `semaforr bench sim`."""

from __future__ import annotations

import json
import os
import time

from services import console


def cmd_simulator(args) -> int:
    from shared.logging import Recording

    from .node import SimulatorNode

    cfg = console.config_of(args)
    console.bus_flags(cfg, args, serve=True)
    rec = Recording(args.run, rrd_path=args.rrd or cfg.log.rrd, connect_url=args.rerun_connect or cfg.log.connect,
                    batch_views=cfg.log.batch_views)
    node = SimulatorNode(cfg, args.world, args.run, rec)
    return console.serve(node, f"simulator ready: run {args.run}, world {node.core.world.name}",
                         args.run if args.until_result else "")


def drive(client, cfg, steps: int, seed: int) -> dict:
    """Reset the simulator and drive it `steps` actions with the wanderer; a summary of the run."""
    from .wanderer import Wanderer

    driver = Wanderer(cfg, seed=seed)
    view = client.reset(seed=seed)
    collisions = 0
    t0 = time.perf_counter()
    for _ in console.progress(range(steps), "steps"):
        view = client.act(view.step, driver.decide(view))
        collisions += view.collided
    wall = time.perf_counter() - t0
    return {"steps": view.step, "sim_time_s": round(view.sim_time_s, 3),
            "final_pose": [round(view.pose.x, 3), round(view.pose.y, 3), round(view.pose.theta, 4)],
            "collisions": collisions, "wall_time_s": round(wall, 3),
            "ms_per_step": round(1000 * wall / max(1, steps), 3)}


def cmd_wander(args) -> int:
    """Drive a running simulator over Zenoh with the scripted wanderer."""
    from shared import bus

    from .client import SimClient

    cfg = console.config_of(args)
    console.client_bus(cfg, args)
    session = bus.open_session(cfg.bus)
    try:
        client = SimClient(session, args.run, cfg.bus.request_timeout_s, cfg.bus.rejoin_timeout_s)
        client.wait_ready(args.wait)
        summary = {"run_id": args.run, **drive(client, cfg, args.steps, args.seed)}
    finally:
        session.close()
    print(json.dumps(summary, indent=2))
    return 0


def cmd_bench_sim(args) -> int:
    from .bench import bench_laser

    cfg = console.config_of(args)
    from shared.logging import print_figures

    print_figures(bench_laser(args.world, cfg, scans=args.scans, reference_scans=args.reference_scans,
                              seed=args.seed), args.json, width=18)
    return 0


def add_commands(c) -> None:
    from worlds import DEFAULT_WORLD

    sim = c.service("simulator", cmd_simulator, "run the simulator node", until_result=True)
    sim.add_argument("--world", default=os.environ.get("SEMAFORR_WORLD", DEFAULT_WORLD),
                     help="built-in name or world file (env SEMAFORR_WORLD)")

    wander = c.service("wander", cmd_wander, "drive a running simulator with the scripted wall-follower")
    wander.add_argument("--steps", type=int, default=int(os.environ.get("SEMAFORR_STEPS", "600")))
    wander.add_argument("--seed", type=int, default=0)
    wander.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the simulator to appear")

    bs = c.bench("sim", cmd_bench_sim, "laser scan speed and worst deviation from the exact reference")
    bs.add_argument("world")
    bs.add_argument("--scans", type=int, default=2000)
    bs.add_argument("--reference-scans", type=int, default=50)
    bs.add_argument("--seed", type=int, default=0)
    bs.add_argument("--json", action="store_true")
