"""The `semaforr` command line.

    semaforr up                      the main job: all five services as processes, explore then a task
    semaforr simulator               run the simulator node alone
    semaforr wander                  drive a running simulator with the scripted wall-follower
    semaforr explore WORLD           HLC exploration: JSON, PNG like the paper's Figures 3-4, .rrd
    semaforr explorer                run the explorer node alone against a running simulator
    semaforr planner                 run the skeleton planner node
    semaforr advisors                run the advisors node (rulings and comments for each step)
    semaforr arbiter [WORLD]         run the arbiter node: a task against the running services
    semaforr run WORLD --targets T   explore, then reach a task's targets (--transport local|zenoh)
    semaforr router                  a Zenoh router (stands in for the eclipse/zenoh image)
    semaforr experiment WORLD ...    SemaFORR vs SemaFORR-A over tasks and repetitions (resumable)
    semaforr report DIR              an experiment's tables, from its run files
    semaforr explain WORLD --from X,Y --to X,Y   a plan said as directions
    semaforr world list|show|info    the worlds
    semaforr bench sim WORLD         laser speed and exactness
    semaforr bench decide WORLD      decision time, a whole run's wall time, Zenoh overhead
    semaforr bench all WORLD         every micro-figure in one table
    semaforr config                  every parameter, its value and its paper section

Every command takes `--config FILE.yaml` and `--set section.field=value` (repeatable).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

from shared.config import Config, ConfigError, describe, load_config

log = logging.getLogger("semaforr")


def _config(args) -> Config:
    return load_config(getattr(args, "config", None), getattr(args, "set", None) or [])


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# -- services -----------------------------------------------------------------------------------

def _bus_from_args(cfg: Config, args, serve: bool) -> None:
    """Endpoint flags: `--listen EP` (peer that others connect to) or `--connect EP` (to a peer or router)."""
    if getattr(args, "connect", None):
        cfg.bus.connect = [args.connect]
        cfg.bus.listen = []
        if args.mode:
            cfg.bus.mode = args.mode
    elif serve:
        cfg.bus.listen = [args.listen or f"tcp/127.0.0.1:{7447}"]
        cfg.bus.mode = args.mode or "peer"


def grid_digest(grid) -> str:
    """A digest of the passage grid (every passage cell with its passage, every obstructed cell):
    two explorers that built the same grid give the same digest."""
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    h.update(np.ascontiguousarray(grid.passage_cells(), dtype="<i8").tobytes())
    h.update(np.ascontiguousarray(grid.obstructed_cells(), dtype="<i8").tobytes())
    return h.hexdigest()


def kept_path(path: str) -> str:
    """`path`, or when a file is there already (a restarted service's crashed recording) the
    next free `name.N.ext` beside it: what the dead process wrote is never overwritten."""
    if not path or not Path(path).exists():
        return path or ""
    p = Path(path)
    n = 1
    while (again := p.with_name(f"{p.stem}.{n}{p.suffix}")).exists():
        n += 1
    return str(again)


def serve(node, ready: str, until_result: str = "") -> int:
    """Run a node until SIGTERM or SIGINT (or, with `until_result` = a run id, until that run's
    result is published: compose's services end with the task), then close it (recordings get
    their footer)."""
    signal.signal(signal.SIGTERM, lambda *_: node.stop())
    signal.signal(signal.SIGINT, lambda *_: node.stop())
    node.start()
    if until_result:
        from shared import bus

        node.until_result = node.session.declare_subscriber(bus.Keys(until_result).arbiter_result,
                                                            lambda _: node.stop())  # kept: dropped, it is gone
    print(ready, flush=True)
    try:
        node.run()
    finally:
        node.close()
    return getattr(node, "exit_code", 0)


def _client_bus(cfg: Config, args) -> None:
    """A service that joins a running system: connect to --connect (default the local simulator)."""
    _bus_from_args(cfg, args, serve=False)
    if not cfg.bus.connect:
        cfg.bus.connect = ["tcp/127.0.0.1:7447"]
    cfg.bus.listen = []


def cmd_simulator(args) -> int:
    from shared.logging import Recording
    from services.simulator.node import SimulatorNode

    cfg = _config(args)
    _bus_from_args(cfg, args, serve=True)
    rec = Recording(args.run, rrd_path=args.rrd or cfg.log.rrd, connect_url=args.rerun_connect or cfg.log.connect)
    node = SimulatorNode(cfg, args.world, args.run, rec)
    return serve(node, f"simulator ready: run {args.run}, world {node.core.world.name}",
                 args.run if args.until_result else "")


def cmd_planner(args) -> int:
    from services.planner.node import PlannerNode

    cfg = _config(args)
    _client_bus(cfg, args)
    return serve(PlannerNode(cfg, args.run), f"planner ready: run {args.run}", args.run if args.until_result else "")


def cmd_advisors(args) -> int:
    from services.advisors.node import AdvisorsNode

    cfg = _config(args)
    _client_bus(cfg, args)
    return serve(AdvisorsNode(cfg, args.run, journal=args.journal, resume=args.resume), f"advisors ready: run {args.run}",
                 args.run if args.until_result else "")


def cmd_arbiter(args) -> int:
    """The arbiter node alone: wait for the explorer's final skeleton (or reset, with --ablation),
    then run the task against the running services; write the run's JSON."""
    from services.arbiter.journal import JournalError
    from services.arbiter.node import ArbiterNode
    from shared import bus
    from shared.logging import Recording
    from worlds import load_world

    cfg = _config(args)
    _client_bus(cfg, args)
    world = load_world(args.world, cfg.robot.radius_m)
    targets = read_targets(world, args.targets or next(iter(world.targets), ""))
    rec = Recording(args.run, rrd_path=kept_path(args.rrd) if args.resume else args.rrd,
                    connect_url=args.rerun_connect or "")
    rec.walls(world.segments)
    rec.targets(world.targets)
    bar = _target_bar(len(targets))
    try:
        journal = args.journal or (f"{args.json}.journal" if args.json else "")
        result = ArbiterNode(cfg, args.run, world, targets, seed=args.seed, ablation=args.ablation, recording=rec,
                             progress=bar, journal=journal, resume=args.resume).run(wait_s=args.wait)
    except bus.ServiceGone as exc:
        print(f"semaforr arbiter: error: {exc}", file=sys.stderr)
        return 3
    except JournalError as exc:
        print(f"semaforr arbiter: error: {exc}", file=sys.stderr)
        return 2
    finally:
        rec.close()
        bar.close()
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    print(json.dumps({k: v for k, v in result.items() if k != "per_target"}), flush=True)
    return 0


def cmd_router(args) -> int:
    from shared import bus

    cfg = _config(args)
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


def child_env(env: dict | None = None) -> dict:
    """The environment for a child service: it imports the same code as this process."""
    env = dict(os.environ if env is None else env)
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH", "")])])
    return env


def spawn_service(argv: list[str], env: dict | None = None) -> subprocess.Popen:
    """Start `semaforr <argv>` as a separate OS process with this interpreter. Its output goes
    to an unnamed temporary file (`stop_service` returns it): a pipe nobody reads fills up and
    blocks a chatty service (the arbiter printing a 41-target result did)."""
    import tempfile

    log = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen([sys.executable, "-m", "services.cli", *argv], env=child_env(env),
                            stdout=log, stderr=subprocess.STDOUT, text=True)
    proc.log = log
    return proc


def stop_service(proc: subprocess.Popen, timeout_s: float = 10.0) -> str:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    log = getattr(proc, "log", None)
    if log is not None:
        log.seek(0)
        return log.read()
    if proc.stdout is None or proc.stdout.closed:
        return ""
    return proc.stdout.read()


def drive(client, cfg: Config, steps: int, seed: int) -> dict:
    """Reset the simulator and drive it `steps` actions with the wanderer; a summary of the run."""
    from services.simulator.wanderer import Wanderer

    driver = Wanderer(cfg, seed=seed)
    view = client.reset(seed=seed)
    collisions = 0
    t0 = time.perf_counter()
    for _ in _progress(range(steps), "steps"):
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
    from services.simulator.client import SimClient

    cfg = _config(args)
    _client_bus(cfg, args)
    session = bus.open_session(cfg.bus)
    try:
        client = SimClient(session, args.run, cfg.bus.request_timeout_s, cfg.bus.rejoin_timeout_s)
        client.wait_ready(args.wait)
        summary = {"run_id": args.run, **drive(client, cfg, args.steps, args.seed)}
    finally:
        session.close()
    print(json.dumps(summary, indent=2))
    return 0


def start_simulator(args, world: str, run_id: str, *extra: str) -> tuple[subprocess.Popen, str]:
    """The simulator as its own process on a free loopback port, with this command's config."""
    endpoint = getattr(args, "listen", "") or f"tcp/127.0.0.1:{free_port()}"
    argv = ["simulator", "--world", world, "--run", run_id, "--listen", endpoint, *extra]
    for item in args.set or []:
        argv += ["--set", item]
    if args.config:
        argv += ["--config", args.config]
    return spawn_service(argv), endpoint


def connect_to(cfg: Config, endpoint: str):
    from shared import bus

    cfg.bus.mode, cfg.bus.listen, cfg.bus.connect = "peer", [], [endpoint]
    return bus.open_session(cfg.bus)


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
    import tempfile

    from worlds import load_world

    cfg = _config(args)
    world = load_world(args.world, cfg.robot.radius_m)
    targets = args.targets or next(iter(world.targets), "")
    if not targets:
        print(f"semaforr: error: {world.name} has no target lists; pass --targets FILE", file=sys.stderr)
        return 2
    if args.minutes is not None:
        args.set = [*(args.set or []), f"explorer.minutes={args.minutes}"]
    run_id = args.run or f"up-{uuid.uuid4().hex[:8]}"
    rrd = str(Path(args.rrd).resolve())
    parts = Path(tempfile.mkdtemp(prefix="semaforr-up-"))
    result = run_system(cfg, args, args.world, targets, run_id, parts, seed=args.seed, rrd=True,
                        timeout_s=args.timeout, record=args.record)
    _merge_rrd(parts, rrd)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    summary = {k: v for k, v in result.items() if k != "per_target"}
    summary["targets"] = targets
    summary["rrd"] = rrd
    print(json.dumps(summary, indent=2))
    print(f"open the recording with: rerun {rrd}")
    return 0


def _progress(it, unit: str):
    """A progress bar on a terminal (tqdm), plain iteration elsewhere."""
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is optional
        return it
    return tqdm(it, unit=unit, disable=not sys.stderr.isatty())


# -- exploration --------------------------------------------------------------------------------

def cmd_explore(args) -> int:
    """HLC on a world, in one process or with the simulator as its own process over Zenoh."""
    from services.explorer.figures import exploration_png
    from services.explorer.node import SkeletonPublisher
    from services.explorer.run import result_json, run_exploration
    from services.simulator.client import LocalSim, SimClient
    from services.simulator.core import Simulator
    from shared.logging import Recording
    from worlds import load_world
    from worlds.native import load_areas

    cfg = _config(args)
    if args.minutes is not None:
        cfg.explorer.minutes = args.minutes
    world = load_world(args.world, cfg.robot.radius_m)
    areas = load_areas(args.truth) if args.truth else None
    run_id = args.run or f"explore-{uuid.uuid4().hex[:8]}"
    rec = Recording(run_id, rrd_path=args.rrd or "", connect_url=args.rerun_connect or "")
    rec.walls(world.segments)
    sim_proc = session = publisher = None
    try:
        if args.transport == "local":
            sim = LocalSim(Simulator(world, cfg), run_id)
        else:
            sim_proc, endpoint = start_simulator(args, args.world, run_id)
            session = connect_to(cfg, endpoint)
            sim = SimClient(session, run_id, cfg.bus.request_timeout_s, cfg.bus.rejoin_timeout_s)
            sim.wait_ready()
            publisher = SkeletonPublisher(session, run_id)
        core, last, wall = run_exploration(sim, cfg, run_id, seed=args.seed, recording=rec, publisher=publisher)
    finally:
        if publisher is not None:
            publisher.close()
        if session is not None:
            session.close()
        if sim_proc is not None:
            stop_service(sim_proc)
        rec.close()
    result = {"run_id": run_id, "transport": args.transport, "seed": args.seed, "minutes": cfg.explorer.minutes,
              **result_json(world, core, last, wall, areas)}
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    if args.png:
        exploration_png(world, core.grid, core.skeleton, core.path, args.png)
    brief = {k: v for k, v in result.items() if k not in ("passage_cells", "obstructed_cells", "regions", "edges",
                                                         "passage_log")}
    print(json.dumps(brief, indent=2))
    return 0


def cmd_explorer(args) -> int:
    """The explorer node alone: drive a running simulator, publish the skeleton, keep serving it."""
    from services.explorer.node import SkeletonPublisher
    from services.explorer.run import run_exploration
    from services.simulator.client import SimClient, ViewFeed
    from shared import bus
    from shared.logging import Recording

    cfg = _config(args)
    if args.minutes is not None:
        cfg.explorer.minutes = args.minutes
    _client_bus(cfg, args)
    rec = Recording(args.run, rrd_path=kept_path(args.rrd) if args.resume else args.rrd,
                    connect_url=args.rerun_connect or "")
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    session = bus.open_session(cfg.bus)
    publisher = sim = None
    try:
        resuming = False
        if args.follow:  # rebuild the model from views others' actions produce (a replay, a live run)
            sim = ViewFeed(session, args.run, args.wait)
        else:
            sim = SimClient(session, args.run, cfg.bus.request_timeout_s, cfg.bus.rejoin_timeout_s)
            sim.wait_ready(args.wait)
        resuming = args.resume and not args.follow and sim.newest() >= 0
        for name in filter(None, (args.wait_for or "").split(",")) if not (args.follow or resuming) else ():
            key = f"{bus.PREFIX}/{args.run}/{name.strip()}/alive"
            if not bus.wait_for_liveliness(session, key, args.wait):
                raise RuntimeError(f"explorer: nothing alive on {key} after {args.wait:g} s")
            time.sleep(0.5)  # let the simulator learn of that service's subscriptions before the first view
        history = sim.history() if resuming else []
        publisher = SkeletonPublisher(session, args.run)
        try:
            core, last, wall = run_exploration(sim, cfg, args.run, seed=args.seed, recording=rec, publisher=publisher,
                                               history=history)
        except bus.ServiceGone as exc:
            print(f"semaforr explorer: error: {exc}", file=sys.stderr)
            return 3
        summary = {"run_id": args.run, "decisions": len(core.points), "sim_time_s": round(last.sim_time_s, 3),
                   "distance_m": round(core.distance_m, 3), "passages": len(core.passages),
                   "grid_sha256": grid_digest(core.grid),
                   "skeleton": {"vertices": len(core.skeleton.regions), "edges": len(core.skeleton.edges),
                                "version": core.skeleton.version}, "wall_time_s": round(wall, 3)}
        if history:
            summary["resumed_from_step"] = history[-1].step
        if args.follow:
            summary["followed"] = True
            summary["divergences"] = len(sim.divergences)
            summary["dropped"] = sim.dropped  # malformed samples on the followed keys
        if args.json:
            Path(args.json).write_text(json.dumps(summary, indent=1))
        print(json.dumps(summary), flush=True)
        if not args.exit:
            stop.wait()  # keep answering snapshot requests (the planner asks later)
    finally:
        if publisher is not None:
            publisher.close()
        if isinstance(sim, ViewFeed):
            sim.close()
        session.close()
        rec.close()
    return 0


# -- navigation -----------------------------------------------------------------------------------

def read_targets(world, spec: str) -> list[tuple[float, float]]:
    """A world's named target list, or a SemaFORR target file (one `x y` per line)."""
    from worlds import WorldError
    from worlds.menge import read_targets as read_conf

    if spec in world.targets:
        return list(world.targets[spec])
    if not Path(spec).exists():
        names = ", ".join(world.targets) or "none"
        raise WorldError(spec, "<targets>", f"no such file, and not a target list of {world.name} ({names})")
    return read_conf(Path(spec))


class _target_bar:
    """A progress bar over targets on a terminal (tqdm); silent elsewhere."""

    def __init__(self, total: int):
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="target", desc="task")

    def __call__(self, done: int, reached: int) -> None:
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(reached=reached)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_system(cfg: Config, args, world_spec: str, targets_spec: str, run_id: str, parts: Path,
               ablation: bool = False, seed: int = 0, minutes: float | None = None, rrd: bool = False,
               timeout_s: float = 3600.0, record: str = "", explorer_json: str = "") -> dict:
    """All five services as separate processes over Zenoh on loopback; the arbiter's JSON.

    Start order matters only once: the advisors and the arbiter must follow `sim/view` before
    the explorer's first action, so the explorer starts after their liveliness tokens are up.
    """
    from shared import bus

    extra = []
    for item in args.set or []:
        extra += ["--set", item]
    if args.config:
        extra += ["--config", args.config]
    rrd_of = (lambda name: ["--rrd", str(parts / f"{name}.rrd")]) if rrd else (lambda name: [])
    sim, endpoint = start_simulator(args, world_spec, run_id, *rrd_of("simulator"))
    procs = [sim]
    recorder = None
    session = connect_to(cfg, endpoint)
    keys = bus.Keys(run_id)
    common = ["--run", run_id, "--connect", endpoint, *extra]
    try:
        if not bus.wait_for_liveliness(session, keys.sim_alive, 60):
            raise RuntimeError(f"the simulator did not come up:\n{stop_service(sim)}")
        if record:
            recorder = spawn_service(["record", "--out", str(Path(record).resolve()), *common])
            if not bus.wait_for_liveliness(session, keys.recorder_alive, 60):
                raise RuntimeError(f"the recorder did not come up:\n{stop_service(recorder)}")
        procs.append(spawn_service(["planner", *common]))
        procs.append(spawn_service(["advisors", *common]))
        for name in ("planner_alive", "advisors_alive"):
            if not bus.wait_for_liveliness(session, keys.key(name), 60):
                raise RuntimeError(f"no {name.split('_')[0]} came up")
        arbiter = spawn_service(["arbiter", world_spec, "--targets", targets_spec, "--seed", str(seed),
                                 "--json", str(parts / "result.json"), *rrd_of("arbiter"),
                                 *(["--ablation"] if ablation else []), *common])
        procs.append(arbiter)
        if not bus.wait_for_liveliness(session, keys.arbiter_alive, 60):
            raise RuntimeError(f"the arbiter did not come up:\n{stop_service(arbiter)}")
        if not ablation:
            procs.append(spawn_service(["explorer", "--exit", "--wait-for", "advisors,arbiter", "--seed", str(seed),
                                        *rrd_of("explorer"),
                                        *(["--json", str(Path(explorer_json).resolve())] if explorer_json else []),
                                        *(["--minutes", str(minutes)] if minutes is not None else []), *common]))
        try:
            arbiter.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise RuntimeError(f"the task did not finish within {timeout_s:g} s") from None
        if arbiter.returncode != 0:
            raise RuntimeError(f"the arbiter exited with {arbiter.returncode}:\n{stop_service(arbiter)}")
        return json.loads((parts / "result.json").read_text())
    finally:
        session.close()
        for proc in reversed(procs):
            if proc is sim and recorder is not None:
                stop_service(recorder)  # everything is in: write the footer before the simulator goes
            stop_service(proc)


def cmd_run(args) -> int:
    import tempfile

    from services.arbiter.run import run_task
    from worlds import load_world

    cfg = _config(args)
    if args.explore_minutes is not None:
        cfg.explorer.minutes = args.explore_minutes
    world = load_world(args.world, cfg.robot.radius_m)
    targets = read_targets(world, args.targets)
    if args.transport == "zenoh":
        if args.explore_minutes is not None:
            args.set = [*(args.set or []), f"explorer.minutes={args.explore_minutes}"]
        run_id = args.run or f"run-{uuid.uuid4().hex[:8]}"
        parts = Path(tempfile.mkdtemp(prefix="semaforr-run-"))
        result = run_system(cfg, args, args.world, args.targets, run_id, parts, args.ablation, args.seed,
                            rrd=bool(args.rrd), record=args.record, explorer_json=args.explorer_json)
        if args.rrd:
            _merge_rrd(parts, str(Path(args.rrd).resolve()))
    else:
        from shared.logging import Recording

        bar = _target_bar(len(targets))
        rec = Recording(args.run or "run", rrd_path=args.rrd) if args.rrd else None
        if rec is not None:
            rec.walls(world.segments)
            rec.targets(world.targets)
        try:
            result = run_task(world, cfg, targets, seed=args.seed, ablation=args.ablation, progress=bar,
                              recording=rec)
        finally:
            bar.close()
            if rec is not None:
                rec.close()
    if args.reach:
        add_reachability(result, world, cfg)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    print(json.dumps({k: v for k, v in result.items() if k != "per_target"}, indent=2))
    return 0


def add_reachability(result: dict, world, cfg: Config, resolution_m: float = 0.02) -> None:
    """Score a run against the physical ceiling: which targets the round body can reach at all on
    the true map (evaluation only; the robot never sees it), success over those, and SPL against
    the shortest collision-free way."""
    from services.experiment.spl import Geodesics, score_run

    score_run(result, Geodesics(world, cfg.robot.radius_m, cfg.navigation.reached_within_m, resolution_m))


def cmd_experiment(args) -> int:
    """SemaFORR and SemaFORR-A on every task and repetition, `--jobs` runs at a time; resumable."""
    from services.experiment.report import write_report
    from services.experiment.runner import run_experiment

    extra = []
    for item in args.set or []:
        extra += ["--set", item]
    if args.config:
        extra += ["--config", str(Path(args.config).resolve())]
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

    def score(result: dict) -> None:  # the true map's ceiling, loaded once, when the first run is in
        from services.experiment.spl import Geodesics, score_run
        from worlds import load_world

        if not geo:
            cfg = _config(args)
            geo["g"] = Geodesics(load_world(args.world, cfg.robot.radius_m), cfg.robot.radius_m,
                                 cfg.navigation.reached_within_m)
        score_run(result, geo["g"])

    status = run_experiment(args.world, tasks, out, repeats=args.repeats, jobs=args.jobs, seed=args.seed,
                            explore_minutes=args.explore_minutes, extra=extra, env=child_env(), progress=progress,
                            transport=args.transport, rrd=args.rrd, score=score)
    if bar is not None:
        bar.close()
    report = write_report(out)
    print(json.dumps({**status, **report}, indent=2))
    return 1 if status["failed"] else 0


def cmd_explain(args) -> int:
    """Explore, plan from --from to --to on the skeleton, and say the plan as directions."""
    from services.explorer.core import skeleton_message
    from services.explorer.run import run_exploration
    from services.planner.core import SkeletonPlanner
    from services.planner.explain import directions
    from services.simulator.client import LocalSim
    from services.simulator.core import Simulator
    from worlds import load_world

    cfg = _config(args)
    if args.minutes is not None:
        cfg.explorer.minutes = args.minutes
    world = load_world(args.world, cfg.robot.radius_m)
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
    regions = core.skeleton.regions

    def passage_of(x: float, y: float):
        for r in regions:
            if r.passage > 0 and r.contains(x, y):
                return r.passage
        return None

    for line in directions([start, *plan.waypoints, goal], None, passage_of):
        print(line)
    return 0


def cmd_report(args) -> int:
    from services.experiment.report import write_report

    print(json.dumps(write_report(Path(args.out)), indent=2))
    return 0


def _merge_rrd(parts: Path, out: str) -> None:
    pieces = sorted(str(p) for p in parts.glob("*.rrd"))
    merged = subprocess.run([sys.executable, "-m", "rerun", "rrd", "merge", *pieces, "-o", out],
                            capture_output=True, text=True)
    if merged.returncode != 0:
        raise RuntimeError(f"rerun rrd merge failed: {merged.stderr}")


# -- worlds -------------------------------------------------------------------------------------

def cmd_world_list(args) -> int:
    from worlds import DEFAULT_WORLD, builtin_names

    for name in builtin_names():
        print(name + ("  (default)" if name == DEFAULT_WORLD else ""))
    return 0


def cmd_world_show(args) -> int:
    from worlds import load_world
    from worlds.render import render_png

    cfg = _config(args)
    world = load_world(args.world, cfg.robot.radius_m)
    render_png(world, args.png)
    print(f"wrote {args.png}")
    return 0


def cmd_world_info(args) -> int:
    from worlds import load_world
    from worlds.render import world_info

    cfg = _config(args)
    info = world_info(load_world(args.world, cfg.robot.radius_m))
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        for key, value in info.items():
            print(f"{key:>14}: {value}")
    return 0


def cmd_world_reach(args) -> int:
    from worlds import load_world
    from worlds.reach import body_space, reachable

    cfg = _config(args)
    world = load_world(args.world, cfg.robot.radius_m)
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


# -- benchmarks ---------------------------------------------------------------------------------

def cmd_bench_sim(args) -> int:
    from services.simulator.bench import bench_laser

    cfg = _config(args)
    result = bench_laser(args.world, cfg, scans=args.scans, reference_scans=args.reference_scans, seed=args.seed)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            print(f"{key:>18}: {value}")
    return 0


def cmd_bench_explore(args) -> int:
    from services.explorer.bench import bench_explore

    cfg = _config(args)
    if args.minutes is not None:
        cfg.explorer.minutes = args.minutes
    seeds = list(range(args.seeds))
    generate = [int(v) for v in args.generate.split(",")] if args.generate else None
    options = json.loads(args.generate_options) if args.generate_options else None
    result = bench_explore(args.world, cfg, seeds, noise=args.noise, truth=args.truth, generate=generate,
                           progress=lambda line: print(line, file=sys.stderr, flush=True), generate_options=options)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    print(json.dumps({"mean": result["mean"], "min": result["min"], "runs": len(result["runs"]),
                      "noise": result["noise"]}, indent=2))
    return 0


def cmd_bench_decide(args) -> int:
    """Decisions (advisors + arbiter) and a whole run, in one process and (with --zenoh) over Zenoh."""
    import tempfile

    from services.arbiter.run import run_task
    from worlds import load_world

    cfg = _config(args)
    if args.minutes is not None:
        cfg.explorer.minutes = args.minutes
        args.set = [*(args.set or []), f"explorer.minutes={args.minutes}"]
    world = load_world(args.world, cfg.robot.radius_m)
    targets = read_targets(world, args.targets or next(iter(world.targets), ""))
    local = run_task(world, cfg, targets, seed=args.seed)
    keep = ("targets_total", "targets_reached", "wall_time_s", "decision_ms", "planning_time_s")
    out = {"world": world.name, "targets": args.targets or next(iter(world.targets), ""),
           "local": {k: local[k] for k in keep}}
    if args.zenoh:
        args.listen, args.run = "", ""
        remote = run_system(cfg, args, args.world, args.targets or next(iter(world.targets)),
                            f"bench-{uuid.uuid4().hex[:8]}", Path(tempfile.mkdtemp(prefix="semaforr-bench-")),
                            seed=args.seed)
        out["zenoh"] = {k: remote[k] for k in keep}
        out["same_trajectory"] = remote["trajectory_sha256"] == local["trajectory_sha256"]
        out["zenoh_overhead_ms_per_decision"] = {
            "median": round(remote["decision_ms"]["median"] - local["decision_ms"]["median"], 3),
            "p95": round(remote["decision_ms"]["p95"] - local["decision_ms"]["p95"], 3)}
    print(json.dumps(out, indent=2))
    return 0


def cmd_bench_all(args) -> int:
    """Every micro-figure in one table (laser, exploration, plan, decision, Zenoh, memory)."""
    from services.bench_all import bench_all, table
    from worlds import load_world

    cfg = _config(args)
    if args.minutes is not None:
        cfg.explorer.minutes = args.minutes
    world = load_world(args.world, cfg.robot.radius_m)
    out = bench_all(args.world, args.targets or next(iter(world.targets), ""), cfg, seed=args.seed,
                    zenoh=not args.no_zenoh, progress=lambda line: print(line, file=sys.stderr, flush=True),
                    env=child_env())
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    print(table(out))
    return 0


def cmd_bench_faults(args) -> int:
    """Each service killed mid-run and restarted; the simulator killed for good (figures on the bus)."""
    from services.faults import bench_faults, table

    only = [n.strip() for n in args.only.split(",") if n.strip()] if args.only else None
    out = bench_faults(args.world, args.targets, args.minutes,
                       progress=lambda line: print(line, file=sys.stderr, flush=True),
                       explorer_at=args.explorer_at, travel_at=args.travel_at,
                       **({"services": [n for n in only if n != "simulator"], "simulator": "simulator" in only}
                          if only else {}))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    print(table(out))
    return 0


def cmd_bench_fuzz(args) -> int:
    """Garbage at every service's keys (then a valid run), and mutated files at the three importers."""
    from services.fuzz_bus import fuzz_system, table
    from worlds.fuzz import fuzz_importers

    say = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    out = {"bus": fuzz_system(args.inputs, args.seed, progress=say)}
    print(table(out["bus"]))
    if not args.no_worlds:
        import tempfile

        say("mutated world files at the three importers ...")
        with tempfile.TemporaryDirectory() as work:
            out["worlds"] = fuzz_importers(args.world_inputs, args.seed, Path(work))
        print()
        print(json.dumps(out["worlds"], indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    bad = [s for s, r in out["bus"]["services"].items() if not r["alive"]]
    return 1 if bad or out["bus"]["valid_run"]["arbiter_exit"] != 0 else 0


def cmd_bench_plan(args) -> int:
    from services.planner.bench import bench_plan

    cfg = _config(args)
    if args.minutes is not None:
        cfg.explorer.minutes = args.minutes
    print(json.dumps(bench_plan(args.world, cfg, queries=args.queries, seed=args.seed), indent=2))
    return 0


def cmd_config(args) -> int:
    cfg = _config(args)
    for key, value, text in describe(cfg):
        print(f"{key} = {value!r}\n    {text}")
    return 0


# -- parser -------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    from worlds import DEFAULT_WORLD

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", help="YAML file of parameters (see `semaforr config`)")
    common.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override one parameter, e.g. --set laser.beams=360 (repeatable)")
    common.add_argument("-v", "--verbose", action="store_true")

    # The top level takes --config and --set too, under their own names: a subcommand's parser
    # would otherwise overwrite them with its defaults (argparse copies every default it has).
    p = argparse.ArgumentParser(prog="semaforr", description=__doc__.split("\n")[0])
    p.add_argument("--config", dest="config_before", default=None, help="YAML file of parameters")
    p.add_argument("--set", dest="set_before", action="append", metavar="KEY=VALUE", default=[],
                   help="override one parameter (repeatable; also after the subcommand)")
    p.add_argument("-v", "--verbose", dest="verbose_before", action="store_true")
    sub = p.add_subparsers(dest="command", required=True)

    up = sub.add_parser("up", parents=[common], help="the main job: all five services as processes, explore then a task")
    up.add_argument("--world", default=DEFAULT_WORLD)
    up.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    up.add_argument("--seed", type=int, default=0)
    up.add_argument("--rrd", default="semaforr-up.rrd")
    up.add_argument("--run", default="", help="run id (default: a fresh one)")
    up.add_argument("--listen", default="", help="endpoint for the simulator (default: a free loopback port)")
    up.add_argument("--targets", default="", help="a target list of the world or a target file (default: its first)")
    up.add_argument("--json", default="", help="write the run's JSON here")
    up.add_argument("--timeout", type=float, default=1800.0, help="seconds to wait for the task to finish")
    up.add_argument("--record", default="", help="also record every sample on the bus to this MCAP file")
    up.set_defaults(func=cmd_up)

    def service(name: str, func, help_text: str):
        s = sub.add_parser(name, parents=[common], help=help_text)
        env = os.environ.get
        s.add_argument("--run", default=env("SEMAFORR_RUN", "default"),
                       help="run id: keys live under semaforr/<run>/ (env SEMAFORR_RUN)")
        s.add_argument("--listen", default=env("SEMAFORR_LISTEN", ""),
                       help="endpoint to listen on as a peer (default tcp/127.0.0.1:7447; env SEMAFORR_LISTEN)")
        s.add_argument("--connect", default=env("SEMAFORR_CONNECT", ""),
                       help="endpoint of a router or peer to connect to instead (env SEMAFORR_CONNECT)")
        s.add_argument("--mode", default=env("SEMAFORR_MODE", ""), choices=["", "peer", "client"],
                       help="Zenoh mode (default: peer; client with --connect to a router; env SEMAFORR_MODE)")
        s.add_argument("--rrd", default=env("SEMAFORR_RRD", ""), help="write a Rerun recording here (env SEMAFORR_RRD)")
        s.add_argument("--rerun-connect", default="", help="stream to a Rerun viewer at this URL instead")
        if name in ("simulator", "planner", "advisors"):
            s.add_argument("--until-result", action="store_true", default=bool(env("SEMAFORR_UNTIL_RESULT")),
                           help="exit once the arbiter publishes the run's result (env SEMAFORR_UNTIL_RESULT)")
        s.set_defaults(func=func)
        return s

    sim = service("simulator", cmd_simulator, "run the simulator node")
    sim.add_argument("--world", default=os.environ.get("SEMAFORR_WORLD", DEFAULT_WORLD),
                     help="built-in name or world file (env SEMAFORR_WORLD)")

    wander = service("wander", cmd_wander, "drive a running simulator with the scripted wall-follower")
    wander.add_argument("--steps", type=int, default=int(os.environ.get("SEMAFORR_STEPS", "600")))
    wander.add_argument("--seed", type=int, default=0)
    wander.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the simulator to appear")

    ex = sub.add_parser("explore", parents=[common], help="HLC exploration of a world: JSON, PNG, .rrd")
    ex.add_argument("world")
    ex.add_argument("--minutes", type=float, default=None, help="simulated minutes (default: explorer.minutes, 20)")
    ex.add_argument("--seed", type=int, default=0)
    ex.add_argument("--json", default="", help="write the result here")
    ex.add_argument("--png", default="", help="draw passages, obstructed cells and the skeleton here")
    ex.add_argument("--rrd", default="", help="write a Rerun recording here")
    ex.add_argument("--rerun-connect", default="", help="stream to a Rerun viewer at this URL instead")
    ex.add_argument("--transport", choices=["local", "zenoh"], default="local",
                    help="local: simulator and explorer cores in this process; zenoh: the simulator as its own "
                         "process, driven over Zenoh")
    ex.add_argument("--truth", default="", help="YAML with `areas` (hallway rectangles) to score a real floor by")
    ex.add_argument("--run", default="", help="run id (default: a fresh one)")
    ex.set_defaults(func=cmd_explore)

    rn = sub.add_parser("run", parents=[common], help="explore, then a task of targets (in one process or five)")
    rn.add_argument("world")
    rn.add_argument("--targets", required=True, help="a target list of the world (e.g. task-1) or a target file")
    rn.add_argument("--explore-minutes", type=float, default=None)
    rn.add_argument("--ablation", action="store_true", help="SemaFORR-A: no exploration, the model from travel only")
    rn.add_argument("--seed", type=int, default=0)
    rn.add_argument("--transport", choices=["local", "zenoh"], default="local",
                    help="local: every core in this process; zenoh: the five services as processes over Zenoh")
    rn.add_argument("--json", default="")
    rn.add_argument("--rrd", default="", help="write a Rerun recording of the travel here (zenoh: merged from "
                                              "every service, exploration included)")
    rn.add_argument("--reach", action="store_true",
                    help="also mark each target reachable or not for the body on the true map (2 cm; ~15 s on "
                         "GCWorld) and give success over the reachable ones")
    rn.add_argument("--run", default="", help="run id (default: a fresh one)")
    rn.add_argument("--listen", default="", help="endpoint for the simulator (default: a free loopback port)")
    rn.add_argument("--record", default="", help="record every sample on the bus to this MCAP file (zenoh transport)")
    rn.add_argument("--explorer-json", default="", help="the explorer's summary (passage grid digest, skeleton) here "
                                                       "(zenoh transport)")
    rn.set_defaults(func=cmd_run)

    xp = sub.add_parser("experiment", parents=[common],
                        help="SemaFORR and SemaFORR-A on every task and repetition, in parallel; resumable")
    xp.add_argument("world")
    xp.add_argument("--tasks", nargs="+", required=True, help="target lists of the world or target files")
    xp.add_argument("--repeats", type=int, default=5)
    xp.add_argument("--explore-minutes", type=float, default=None)
    xp.add_argument("--jobs", type=int, default=2, help="runs at a time (each its own process)")
    xp.add_argument("--seed", type=int, default=0, help="repetition r runs with seed + r")
    xp.add_argument("--out", required=True, help="folder for runs/*.json, tables.md and CSV")
    xp.add_argument("--transport", choices=["local", "zenoh"], default="local",
                    help="local: the cores in worker processes (default); zenoh: each run the five services")
    xp.add_argument("--rrd", action="store_true", help="also keep each run's Rerun recording (runs/NAME.rrd; large)")
    xp.set_defaults(func=cmd_experiment)

    xe = sub.add_parser("explain", parents=[common], help="after exploring, a plan said as directions")
    xe.add_argument("world")
    xe.add_argument("--from", dest="from_", required=True, help="X,Y in metres")
    xe.add_argument("--to", required=True, help="X,Y in metres")
    xe.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    xe.add_argument("--seed", type=int, default=0)
    xe.set_defaults(func=cmd_explain)

    rp = sub.add_parser("report", parents=[common], help="rebuild an experiment's tables from its run files")
    rp.add_argument("out")
    rp.set_defaults(func=cmd_report)

    exn = service("explorer", cmd_explorer, "run the explorer node against a running simulator")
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
                     help="comma-separated services (e.g. advisors,arbiter) whose liveliness to wait for before "
                          "the first action: they learn from every view (env SEMAFORR_WAIT_FOR)")

    service("planner", cmd_planner, "run the skeleton planner node (plans on the newest skeleton)")
    adv = service("advisors", cmd_advisors, "run the advisors node (follows sim/view, answers advisors/advise)")
    adv.add_argument("--journal", default=os.environ.get("SEMAFORR_ADVISORS_JOURNAL", ""),
                     help="write every request answered here first (env SEMAFORR_ADVISORS_JOURNAL)")
    adv.add_argument("--resume", action="store_true", default=bool(os.environ.get("SEMAFORR_RESUME")),
                     help="a restart: answer the journal's requests again over the simulator's views, so the "
                          "advisors' memory is what it was (env SEMAFORR_RESUME)")
    arb = service("arbiter", cmd_arbiter, "run the arbiter node: a task of targets against the running services")
    arb.add_argument("world", nargs="?", default=os.environ.get("SEMAFORR_WORLD", DEFAULT_WORLD),
                     help="the world (its target lists, and scoring coverage; never used to decide; env SEMAFORR_WORLD)")
    arb.add_argument("--targets", default=os.environ.get("SEMAFORR_TARGETS", ""),
                     help="a target list of the world or a target file (default: its first list; env SEMAFORR_TARGETS)")
    arb.add_argument("--ablation", action="store_true", help="SemaFORR-A: no explorer; reset the simulator itself")
    arb.add_argument("--seed", type=int, default=0)
    arb.add_argument("--json", default="", help="write the run's JSON here")
    arb.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the other services")
    arb.add_argument("--journal", default=os.environ.get("SEMAFORR_JOURNAL", ""),
                     help="write the task's position here as it goes (default: the --json path + .journal; env "
                          "SEMAFORR_JOURNAL)")
    arb.add_argument("--resume", action="store_true", default=bool(os.environ.get("SEMAFORR_RESUME")),
                     help="take up this run's task from its journal if travel had begun (a restarted arbiter; env "
                          "SEMAFORR_RESUME)")

    from services.recorder.commands import add_parsers as recorder_parsers

    recorder_parsers(sub, common, service)

    router = sub.add_parser("router", parents=[common], help="a Zenoh router in Python (for compose and tests)")
    router.add_argument("--listen", default="tcp/0.0.0.0:7447")
    router.add_argument("--security", default="", help="security YAML: users, TLS, access control (docs/SECURITY.md)")
    router.set_defaults(func=cmd_router)

    world = sub.add_parser("world", parents=[common], help="list, draw and describe worlds")
    wsub = world.add_subparsers(dest="world_command", required=True)
    wl = wsub.add_parser("list", parents=[common], help="the built-in worlds")
    wl.set_defaults(func=cmd_world_list)
    ws = wsub.add_parser("show", parents=[common], help="draw a world with its start and targets")
    ws.add_argument("world")
    ws.add_argument("--png", required=True)
    ws.set_defaults(func=cmd_world_show)
    wi = wsub.add_parser("info", parents=[common], help="size, segments and free area")
    wi.add_argument("world")
    wi.add_argument("--json", action="store_true")
    wi.set_defaults(func=cmd_world_info)

    wr = wsub.add_parser("reach", parents=[common], help="which targets the body can reach at all (true map)")
    wr.add_argument("world")
    wr.add_argument("--within", type=float, default=None, help="reach rule, metres (default navigation.reached_within_m)")
    wr.add_argument("--resolution", type=float, default=0.02)
    wr.set_defaults(func=cmd_world_reach)

    bench = sub.add_parser("bench", parents=[common], help="benchmarks that print figures")
    bsub = bench.add_subparsers(dest="bench_command", required=True)
    bs = bsub.add_parser("sim", parents=[common], help="laser scan speed and worst deviation from the exact reference")
    bs.add_argument("world")
    bs.add_argument("--scans", type=int, default=2000)
    bs.add_argument("--reference-scans", type=int, default=50)
    bs.add_argument("--seed", type=int, default=0)
    bs.add_argument("--json", action="store_true")
    bs.set_defaults(func=cmd_bench_sim)

    be = bsub.add_parser("explore", parents=[common], help="exploration figures over seeds (seed = start heading)")
    be.add_argument("world", nargs="*", help="worlds (built-in names or paths)")
    be.add_argument("--seeds", type=int, default=5)
    be.add_argument("--minutes", type=float, default=None)
    be.add_argument("--truth", default="", help="hallway labels (YAML `areas`) for the given world(s)")
    be.add_argument("--generate", default="", help="also explore generated floors with these seeds, e.g. 100,101")
    be.add_argument("--generate-options", default="", help='generator options as JSON, e.g. '
                    '\'{"hall_width_m": [2.6, 3.0], "large_rooms": 4}\' (see worlds.generator.OfficeOptions)')
    be.add_argument("--noise", action="store_true", help="also seeded motion, heading and range noise (harder)")
    be.add_argument("--json", default="")
    be.set_defaults(func=cmd_bench_explore)

    bp = bsub.add_parser("plan", parents=[common], help="skeleton plans vs the grid baseline, after exploring")
    bp.add_argument("world")
    bp.add_argument("--queries", type=int, default=40)
    bp.add_argument("--minutes", type=float, default=None)
    bp.add_argument("--seed", type=int, default=0)
    bp.set_defaults(func=cmd_bench_plan)

    bd = bsub.add_parser("decide", parents=[common],
                         help="decision time (advisors + arbiter) and a whole run's wall time; --zenoh: both wirings")
    bd.add_argument("world")
    bd.add_argument("--targets", default="", help="a target list or file (default: the world's first list)")
    bd.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    bd.add_argument("--seed", type=int, default=0)
    bd.add_argument("--zenoh", action="store_true", help="also run the five services over Zenoh and compare")
    bd.set_defaults(func=cmd_bench_decide)

    ba = bsub.add_parser("all", parents=[common], help="every micro-figure in one table")
    ba.add_argument("world")
    ba.add_argument("--targets", default="", help="a target list or file (default: the world's first list)")
    ba.add_argument("--minutes", type=float, default=None, help="simulated minutes of exploration (default 20)")
    ba.add_argument("--seed", type=int, default=0)
    ba.add_argument("--no-zenoh", action="store_true", help="skip the run over Zenoh")
    ba.add_argument("--json", default="", help="also write the figures as JSON here")
    ba.set_defaults(func=cmd_bench_all)

    bf = bsub.add_parser("faults", parents=[common],
                         help="kill each service mid-run and restart it: time to notice, to recover, and the run")
    bf.add_argument("world", nargs="?", default="small-office")
    bf.add_argument("--targets", default="task-1")
    bf.add_argument("--minutes", type=float, default=2.0, help="simulated minutes of exploration")
    bf.add_argument("--explorer-at", type=int, default=40, help="kill the explorer at this step")
    bf.add_argument("--travel-at", type=int, default=30, help="kill the others this many steps into the travel")
    bf.add_argument("--only", default="", help="comma-separated: explorer, planner, advisors, arbiter, simulator")
    bf.add_argument("--json", default="")
    bf.set_defaults(func=cmd_bench_faults)

    bz = bsub.add_parser("fuzz", parents=[common],
                         help="garbage at every service's keys, then a valid run; mutated files at the importers")
    bz.add_argument("--inputs", type=int, default=200, help="garbage payloads per key")
    bz.add_argument("--world-inputs", type=int, default=300, help="mutated files per world format")
    bz.add_argument("--seed", type=int, default=0)
    bz.add_argument("--no-worlds", action="store_true", help="skip the world importers")
    bz.add_argument("--json", default="")
    bz.set_defaults(func=cmd_bench_fuzz)

    c = sub.add_parser("config", parents=[common], help="print every parameter with its doc")
    c.set_defaults(func=cmd_config)
    return p


def main(argv: list[str] | None = None) -> int:
    from worlds import WorldError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.config_before and getattr(args, "config", None) and args.config_before != args.config:
        parser.error("--config is given twice (before and after the subcommand)")
    args.config = getattr(args, "config", None) or args.config_before
    args.set = [*args.set_before, *(getattr(args, "set", None) or [])]
    args.verbose = getattr(args, "verbose", False) or args.verbose_before
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s", stream=sys.stderr)
    try:
        return args.func(args)
    except (ConfigError, WorldError) as exc:
        print(f"semaforr: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
