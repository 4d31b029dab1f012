"""One way to start things: the table of services, how each starts, what it waits for.

Every service runs as its own OS process, `python -m services.cli <service> ...`, a peer of the
simulator's loopback endpoint (multicast scouting off). `SERVICES` says, for each, the command
line it gets from a `Plan` (what the services of one run share: world, targets, run id,
endpoint, config, seed, where files go) and the liveliness token it holds. A `System` starts
the simulator, then the others together (each waits for what it needs: the explorer for the
tokens of the services that follow `sim/view`, before its first action); `run_system` is a
whole run. With `Plan.placement` `auto` (the default; `off`, or `SEMAFORR_PLACEMENT=off`, leaves
it to the scheduler) each service of the lock-step chain is kept on one CPU and the advisors on
another (`shared.cpus`).

`semaforr up`, `semaforr run --transport zenoh`, `semaforr bench decide --zenoh`, `bench all`,
`bench faults` and `bench fuzz` (`services.faults.Drill`), and the integration tests all start
services through this module.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from shared import bus, cpus
from shared.config import Config

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback_endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


def child_env(env: dict | None = None) -> dict:
    """The environment for a child service: it imports the same code as this process."""
    env = dict(os.environ if env is None else env)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH", "")])])
    return env


def spawn(argv: list[str], env: dict | None = None) -> subprocess.Popen:
    """Start `semaforr <argv>` as a separate OS process with this interpreter. Its output goes
    to an unnamed temporary file (`stop` returns it): a pipe nobody reads fills up and blocks a
    chatty service (the arbiter printing a 41-target result did)."""
    out = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen([sys.executable, "-m", "services.cli", *argv], env=child_env(env),
                            stdout=out, stderr=subprocess.STDOUT, text=True)
    proc.log = out
    return proc


def stop(proc: subprocess.Popen, timeout_s: float = 10.0, signalled: bool = False) -> str:
    """SIGTERM (then SIGKILL after `timeout_s`); everything the process printed. `signalled`:
    the SIGTERM was sent already (several processes told at once), only wait."""
    if proc.poll() is None:
        if not signalled:
            proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    out = getattr(proc, "log", None)
    if out is not None:
        out.seek(0)
        return out.read()
    if proc.stdout is None or proc.stdout.closed:
        return ""
    return proc.stdout.read()


def connect(endpoint: str, config: Config | None = None):
    """A peer session of this process to a run's endpoint (to watch liveliness, ask for stats)."""
    cfg = config or Config()
    cfg.bus.mode, cfg.bus.listen, cfg.bus.connect = "peer", [], [endpoint]
    return bus.open_session(cfg.bus)


@dataclass
class Plan:
    """What the services of one run share."""

    world: str
    targets: str = ""
    run_id: str = "run"
    endpoint: str = field(default_factory=loopback_endpoint)
    config_args: list[str] = field(default_factory=list)  # --config / --set, given to every service
    seed: int = 0
    ablation: bool = False  # SemaFORR-A: no explorer; the arbiter resets the simulator
    minutes: float | None = None  # the explorer's --minutes
    out: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="semaforr-run-")))
    rrd: bool = False  # each service writes out/<name>.rrd
    record: str = ""  # a recorder writes every sample here (MCAP)
    resume: bool = False  # every service that can takes up its state when restarted (faults, compose)
    explorer_json: str = ""
    png: str = ""  # the arbiter draws the run here (services.arbiter.figure)
    rerun_connect: str = ""  # with rrd: every service also streams its recording here (a live viewer)
    robot: list[str] | None = None  # a ROS 2 robot in the simulator's place: `semaforr robot` with these flags
    # auto: the lock-step chain on one CPU and the advisors on another (shared.cpus); off: the scheduler's
    placement: str = field(default_factory=cpus.default_mode)


    @property
    def result(self) -> Path:
        return self.out / "result.json"

    def common(self) -> list[str]:
        return ["--run", self.run_id, "--connect", self.endpoint, *self.config_args]

    def rrd_of(self, name: str) -> list[str]:
        if not self.rrd:
            return []
        return ["--rrd", str(self.out / f"{name}.rrd"), *(["--rerun-connect", self.rerun_connect]
                                                        if self.rerun_connect else [])]

    def resume_flags(self, *more: str) -> list[str]:
        return ["--resume", *more] if self.resume else []


@dataclass(frozen=True)
class ServiceSpec:
    name: str
    token: str  # its liveliness token's service name (`sim` for the simulator), see shared.keys
    argv: Callable[[Plan], list[str]]
    wait_token: bool = True  # start the next service only once this one's token is up


SERVICES: dict[str, ServiceSpec] = {s.name: s for s in (
    ServiceSpec("simulator", "sim", lambda p: ["simulator", "--world", p.world, "--run", p.run_id,
                                               "--listen", p.endpoint, *p.rrd_of("simulator"), *p.config_args]),
    # `semaforr robot` holds the simulator's keys and token: a plan with `robot` runs it in the simulator's slot
    ServiceSpec("robot", "sim", lambda p: ["robot", "--world", p.world, "--run", p.run_id, "--listen", p.endpoint,
                                           *(p.robot or []), *p.rrd_of("robot"), *p.config_args]),
    ServiceSpec("recorder", "recorder", lambda p: ["record", "--out", str(Path(p.record).resolve()), *p.common()]),
    ServiceSpec("planner", "planner", lambda p: ["planner", *p.common()]),
    ServiceSpec("advisors", "advisors", lambda p: ["advisors", *p.resume_flags("--journal",
                                                                               str(p.out / "advisors.journal")),
                                                   *p.common()]),
    ServiceSpec("arbiter", "arbiter", lambda p: ["arbiter", p.world, "--targets", p.targets, "--seed", str(p.seed),
                                                 "--json", str(p.result), *p.rrd_of("arbiter"),
                                                 *(["--png", str(Path(p.png).resolve())] if p.png else []),
                                                 *(["--ablation"] if p.ablation else []), *p.resume_flags(),
                                                 *p.common()]),
    # The explorer's token comes only once it has seen the tokens of every service that follows
    # its views or skeletons (it waits for them: the advisors and the arbiter learn from every
    # view), so nothing waits on it here.
    ServiceSpec("explorer", "explorer", lambda p: ["explorer", "--exit", "--wait-for", ",".join(
        (["recorder"] if p.record else []) + ["planner", "advisors", "arbiter"]),
                                                   "--seed", str(p.seed), *p.resume_flags(), *p.rrd_of("explorer"),
                                                   *(["--json", str(Path(p.explorer_json).resolve())]
                                                     if p.explorer_json else []),
                                                   *(["--minutes", f"{p.minutes:g}"] if p.minutes is not None
                                                     else []), *p.common()], wait_token=False),
)}
ORDER = ("simulator", "recorder", "planner", "advisors", "arbiter", "explorer")
# stopped last to first, but the recorder just before the simulator: everything is in, and its
# footer is written before the simulator's views stop
STOP_ORDER = ("explorer", "arbiter", "advisors", "planner", "recorder", "simulator")
# ... in these waves: the services of a wave are told to stop together and waited for together
STOP_WAVES = (("explorer", "arbiter", "advisors", "planner"), ("recorder",), ("simulator",))


class System:
    """The services of one plan as processes, and a session of this process that watches their
    liveliness (`presence`)."""

    def __init__(self, plan: Plan, names: tuple[str, ...] | None = None, up_timeout_s: float = 60.0):
        self.plan = plan
        wanted = names or tuple(n for n in ORDER if (n != "recorder" or plan.record)
                                and (n != "explorer" or not plan.ablation))
        self.names = [n for n in ORDER if n in wanted]
        self.commands = {n: SERVICES[n].argv(plan) for n in self.names}  # a caller may adjust one
        if plan.robot is not None and "simulator" in self.commands:
            self.commands["simulator"] = SERVICES["robot"].argv(plan)
        self.up_timeout_s = up_timeout_s
        self.cpus = cpus.placement(self.names, cpus.available(), plan.placement)  # SEMAFORR_CPUS of each
        self.procs: dict[str, subprocess.Popen] = {}
        self.outputs: dict[str, list[str]] = {}  # what each stopped process printed, oldest first
        self.session = None
        self.presence: bus.Presence | None = None

    def start(self, hold: tuple[str, ...] = ()) -> "System":
        """Start every service but those in `hold` (start them later with `start_service`).

        The first (the simulator, which listens on the run's endpoint) is up before the others
        start; they then start together, so their imports and sessions (seconds each) overlap,
        and this returns once every token waited for is up. What each needs before it acts it
        waits for itself: the advisors and the arbiter the simulator, the explorer every
        service that follows its views (`SERVICES`)."""
        self.plan.out.mkdir(parents=True, exist_ok=True)
        names = [n for n in self.names if n not in hold]
        for k, name in enumerate(names):
            self._spawn(name)
            if k == 0 and SERVICES[name].wait_token:
                self.wait_up(name)
        for name in names[1:]:
            if SERVICES[name].wait_token:
                self.wait_up(name)
        return self

    def start_service(self, name: str) -> None:
        """Start one service and wait for its token (one restarted by a fault drill, one held)."""
        self._spawn(name)
        if SERVICES[name].wait_token:
            self.wait_up(name)

    def _spawn(self, name: str) -> None:
        env = dict(os.environ)
        env.pop(cpus.ENV, None)  # this process's own placement is not its services'
        if name in self.cpus:
            env[cpus.ENV] = self.cpus[name]
        self.procs[name] = spawn(self.commands[name], env)
        if self.session is None:  # the simulator listens on the endpoint: connect once it is started
            self.session = connect(self.plan.endpoint)
            self.presence = bus.Presence(self.session, self.plan.run_id, [SERVICES[n].token for n in ORDER], warn=False)

    def wait_up(self, name: str, timeout_s: float | None = None) -> None:
        if not self.presence.wait(SERVICES[name].token, self.up_timeout_s if timeout_s is None else timeout_s):
            raise RuntimeError(f"the {name} did not come up:\n{self.stop(name)}")

    def wait(self, name: str, timeout_s: float) -> int:
        """Wait for a service to exit by itself; its exit code."""
        try:
            return self.procs[name].wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise TimeoutError(f"the {name} did not finish within {timeout_s:g} s") from None

    def stop(self, name: str, signalled: bool = False) -> str:
        proc = self.procs.get(name)
        if proc is None:
            return ""
        out = stop(proc, signalled=signalled)
        self.outputs.setdefault(name, []).append(out)
        return out

    def close(self) -> dict[str, str]:
        if self.presence is not None:  # first: services stopped on purpose are not "gone"
            self.presence.undeclare()
            self.presence = None
        outs: dict[str, str] = {}
        for wave in STOP_WAVES:
            names = [n for n in wave if n in self.procs]
            for name in names:  # each is told first, so their shutdowns overlap
                if self.procs[name].poll() is None:
                    self.procs[name].send_signal(signal.SIGTERM)
            outs.update({name: self.stop(name, signalled=True) for name in names})
        if self.session is not None:
            self.session.close()
            self.session = None
        return outs

    def __enter__(self) -> "System":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


def run_system(plan: Plan, timeout_s: float = 3600.0, watch: Callable[[System], Callable[[], None]] | None = None,
               keep: bool = True) -> dict:
    """All the plan's services as separate processes over Zenoh on loopback; the arbiter's JSON.

    `watch(system)`, once every service is started, may listen on `system.session` (progress
    on a terminal); what it returns is called when the run ends. Without `keep`, the plan's
    folder (its services' parts: result, journals, recordings) is removed once the run has
    succeeded; a failed run's is left for a person to read."""
    system = System(plan)
    done = result = None
    try:
        system.start()
        done = watch(system) if watch is not None else None
        code = system.wait("arbiter", timeout_s)
        if code != 0:
            raise RuntimeError(f"the arbiter exited with {code}:\n{system.stop('arbiter')}")
        result = json.loads(plan.result.read_text())
        return result
    finally:
        if done is not None:
            done()
        system.close()
        if not keep and result is not None:
            shutil.rmtree(plan.out, ignore_errors=True)
