"""What every subcommand shares: the config from its flags, the bus flags, the flags of a
service, running a node in this process until a signal, and progress bars.

The subcommands live beside what they run (`services/<name>/commands.py`, `worlds/commands.py`,
`services/commands.py` for the whole system); `services/cli.py` only gathers their parsers and
dispatches. Nothing here decides anything.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

from shared import bus
from shared.config import Config, load_config, override, validate


def config_of(args, *flags: tuple[str, str, object]) -> Config:
    """The config of `--config` and `--set`, then each command-line flag that sets a parameter,
    given as (flag, key, value) and applied when the value is not None: validated the way a
    `--set` is, and named in the error (`--minutes -1: explorer.minutes: must be >= 0, got -1`)."""
    cfg = load_config(getattr(args, "config", None), getattr(args, "set", None) or [], getattr(args, "profile", None))
    for flag, key, value in flags:
        if value is not None:
            override(cfg, key, value, flag=flag)
    return cfg


def config_args(args) -> list[str]:
    """The `--config` and `--set` flags again, for the services this command starts."""
    extra = ["--profile", args.profile] if getattr(args, "profile", None) else []
    for item in getattr(args, "set", None) or []:
        extra += ["--set", item]
    if getattr(args, "config", None):
        extra += ["--config", os.path.abspath(args.config)]
    return extra


def cache_dir() -> Path:
    """Where computed-once data is kept between commands (`$SEMAFORR_CACHE`, else the XDG cache)."""
    if os.environ.get("SEMAFORR_CACHE"):
        return Path(os.environ["SEMAFORR_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "semaforr"


def geodesics(cfg: Config, world):
    """The true map's ceiling for scoring (`services.experiment.spl`), its 2 cm body space computed
    once per world and kept in the cache."""
    from services.experiment.spl import Geodesics
    from worlds.reach import load_or_make

    space = load_or_make(world, cfg.robot.radius_m, 0.02, cache_dir() / "body-space")
    return Geodesics(world, cfg.robot.radius_m, cfg.navigation.reached_within_m, 0.02, space=space)


def bus_flags(cfg: Config, args, serve: bool) -> None:
    """Endpoint flags: `--listen EP` (a peer others connect to) or `--connect EP` (to a peer or router)."""
    if getattr(args, "connect", None):
        cfg.bus.connect = [args.connect]
        cfg.bus.listen = []
        if args.mode:
            cfg.bus.mode = args.mode
    elif serve:
        cfg.bus.listen = [args.listen or bus.DEFAULT_ENDPOINT]
        cfg.bus.mode = args.mode or "peer"
    validate(cfg)


def client_bus(cfg: Config, args) -> None:
    """A service that joins a running system: connect to --connect (default the local simulator)."""
    bus_flags(cfg, args, serve=False)
    if not cfg.bus.connect:
        cfg.bus.connect = [bus.DEFAULT_ENDPOINT]
    cfg.bus.listen = []
    validate(cfg)


def add_placement(parser) -> None:
    """`--placement`, for a command that starts the services as processes (`shared.cpus`)."""
    from shared import cpus

    parser.add_argument("--placement", choices=list(cpus.MODES), default=cpus.default_mode(),
                        help="where the services run (Linux): auto keeps the lock-step chain (simulator, explorer, "
                             "arbiter) on one CPU and the advisors on another; off leaves it to the scheduler "
                             "(env SEMAFORR_PLACEMENT)")


def add_service(sub, common, name: str, func, help_text: str, until_result: bool = False):
    """A service's subcommand with the flags every service takes (each also from the environment,
    which the compose file uses)."""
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
    if until_result:
        s.add_argument("--until-result", action="store_true", default=bool(env("SEMAFORR_UNTIL_RESULT")),
                       help="exit once the arbiter publishes the run's result (env SEMAFORR_UNTIL_RESULT)")
    s.set_defaults(func=func)
    return s


def serve(node, ready: str, until_result: str = "") -> int:
    """Run a node until SIGTERM or SIGINT (or, with `until_result` = a run id, until that run's
    result is published: compose's services end with the task), then close it (recordings get
    their footer)."""
    signal.signal(signal.SIGTERM, lambda *_: node.stop())
    signal.signal(signal.SIGINT, lambda *_: node.stop())
    node.start()
    if until_result:
        node.until_result = node.session.declare_subscriber(bus.Keys(until_result).arbiter_result,
                                                            lambda _: node.stop())  # kept: dropped, it is gone
    print(ready, flush=True)
    try:
        node.run()
    finally:
        node.close()
    return getattr(node, "exit_code", 0)


def error(command: str, exc) -> None:
    print(f"semaforr {command}: error: {exc}", file=sys.stderr)


def progress(it, unit: str):
    """A progress bar on a terminal (tqdm), plain iteration elsewhere."""
    from tqdm import tqdm

    return tqdm(it, unit=unit, disable=not sys.stderr.isatty())


def say(line: str) -> None:
    """Progress as lines on stderr (long benchmarks)."""
    print(line, file=sys.stderr, flush=True)


class TargetBar:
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


def print_json(result: dict, drop: tuple[str, ...] = ("per_target",), indent: int | None = 2) -> None:
    print(json.dumps({k: v for k, v in result.items() if k not in drop}, indent=indent), flush=True)


def write_json(result: dict, path: str, drop: tuple[str, ...] = ("per_target",)) -> str:
    """The full result to `path`, or with `-` today's JSON on stdout (for scripts; `drop` keeps
    the bulky keys off the terminal). Returns the path written ("" for stdout)."""
    if path == "-":
        print_json(result, drop=drop)
        return ""
    from pathlib import Path

    Path(path).write_text(json.dumps(result, indent=1))
    return path


def opener(path: str) -> str:
    """The command that opens a file we write, by its kind."""
    p = str(path)
    if p.endswith(".rrd"):
        return f"rerun {p}"
    if p.endswith(".json"):
        return f"python -m json.tool {p} | less"
    if p.endswith(".png"):
        return f"xdg-open {p}"
    if p.endswith("-ros2.mcap") or p.endswith(".ros2.mcap"):
        return f"ros2 bag info {p}   (or open it in Foxglove)"
    if p.endswith(".mcap"):
        return f"semaforr replay {p} --info"
    return ""


def summary(title: str, rows: list[tuple[str, str]], files: list[str]) -> None:
    """A few lines for a person: what ran, what it reached, and where the files are (each with
    the command that opens it)."""
    print(title)
    width = max([len(k) for k, _ in rows] + [5])
    for key, value in rows:
        print(f"  {key:<{width}}  {value}")
    files = [f for f in files if f]
    if files:
        print("  files")
        name = max(len(str(f)) for f in files)
        for f in files:
            print(f"    {str(f):<{name}}  {opener(f)}".rstrip())
    sys.stdout.flush()


def task_rows(result: dict) -> list[tuple[str, str]]:
    """The summary lines of a task's result (`semaforr up`, `semaforr run`)."""
    rows = [("reached", f"{result['targets_reached']} of {result['targets_total']} targets"),
            ("travel", f"{result['travel_time_s']:.1f} s, {result['distance_m']:.1f} m")]
    if result.get("exploration_time_s"):
        rows.append(("exploration", f"{result['exploration_time_s']:.1f} s, "
                                    f"{result.get('exploration_distance_m', 0.0):.1f} m"))
    rows.append(("coverage", f"{result['coverage_initial']:.3f} after exploration, "
                             f"{result['coverage_final']:.3f} after the task"))
    sk = result.get("skeleton", {})
    if sk:
        rows.append(("skeleton", f"{sk.get('vertices', 0)} regions, {sk.get('edges', 0)} edges"))
    return rows


class RunProgress:
    """`semaforr up`'s progress on a terminal: the exploration's simulated minutes, then targets
    done out of the total with the ETA, from the run's own `sim/view` and `arbiter/decision`
    samples (this process only listens; it decides nothing). Silent off a terminal."""

    def __init__(self, session, run_id: str, minutes: float, targets: int):
        self.bars: dict[str, object] = {}
        self.subs = []
        if session is None or not sys.stderr.isatty():
            return
        from tqdm import tqdm

        from shared.messages import DecisionRecord, MessageError, View, decode

        self.explore = tqdm(total=round(minutes, 1), unit="sim min", desc="explore", bar_format=(
            "{desc}: {n:.1f}/{total:.1f} sim min |{bar}| {elapsed}<{remaining}"))
        self.task = None
        self.targets = targets
        self.done = -1

        def on_view(v: View) -> None:
            if self.task is None:
                self.explore.n = min(self.explore.total, round(v.sim_time_s / 60.0, 1))
                self.explore.refresh()

        def on_decision(d: DecisionRecord) -> None:
            if self.task is None:
                self.explore.close()
                self.task = tqdm(total=self.targets, unit="target", desc="task")
            if d.target_index > self.done:
                self.task.update(d.target_index - max(self.done, 0))
                self.done = d.target_index

        def decoded(cls, then):
            def handler(sample) -> None:
                try:
                    msg = decode(sample.payload.to_bytes(), cls)
                except MessageError:
                    return
                then(msg)
            return handler

        k = bus.Keys(run_id)
        self.subs = [session.declare_subscriber(k.sim_view, decoded(View, on_view)),
                     session.declare_subscriber(k.arbiter_decision, decoded(DecisionRecord, on_decision))]

    def close(self) -> None:
        for s in self.subs:
            s.undeclare()
        self.subs = []
        if getattr(self, "task", None) is not None:
            self.task.update(self.targets - self.task.n)
            self.task.close()
        elif hasattr(self, "explore"):
            self.explore.close()


class WebViewer:
    """`--serve-web`: Rerun's web viewer and its gRPC proxy on loopback (`rerun --serve-web`), so
    a person on a headless machine watches the run live in a browser (through an SSH tunnel to
    the two ports). Nothing starts unless asked; `close()` stops it."""

    def __init__(self, wait_s: float = 20.0):
        import socket
        import subprocess
        import time

        from services.launch import free_port

        self.grpc_port, self.web_port = free_port(), free_port()
        self.proc = subprocess.Popen([sys.executable, "-m", "rerun", "--serve-web", "--bind", "127.0.0.1",
                                      "--port", str(self.grpc_port), "--web-viewer-port", str(self.web_port)],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     start_new_session=True)  # `python -m rerun` runs the viewer as its child
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:  # the services connect once the proxy listens
            try:
                socket.create_connection(("127.0.0.1", self.grpc_port), timeout=0.5).close()
                break
            except OSError:
                time.sleep(0.2)

    @property
    def proxy(self) -> str:
        return f"rerun+http://127.0.0.1:{self.grpc_port}/proxy"

    @property
    def page(self) -> str:
        from urllib.parse import quote

        return f"http://127.0.0.1:{self.web_port}/?url={quote(self.proxy, safe='')}"

    def close(self) -> None:
        """Stop the server: its process group (the wrapper and the viewer binary it started)."""
        import subprocess

        try:
            os.killpg(self.proc.pid, signal.SIGTERM)
            self.proc.wait(10)
        except ProcessLookupError:
            pass
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
