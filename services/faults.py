"""Fault drills: the five services as OS processes, one of them killed mid-run and started again.

`Drill` starts the simulator, planner, advisors, arbiter and explorer (and a recorder) the way
`docker compose` does: each its own process, the explorer and arbiter with `--resume`, so the
same command line serves a first start and a restart. `kill(name, signal)` waits until the
others' liveliness shows the loss; `restart(name)` starts the same command again and waits for
its token. The times are measured from outside, on the bus: the kill, the token going, the
token back, the next step after it. `semaforr bench faults` prints them for every service.
"""

from __future__ import annotations

import json
import signal
import tempfile
import time
from pathlib import Path

from shared import bus
from shared.messages import NodeStats, decode

from .launch import SERVICES as SPECS
from .launch import Plan, System, spawn

DRILLED = ("explorer", "planner", "advisors", "arbiter")  # killed and restarted, one per run


class Drill(System):
    """The services of a run the way compose starts them (`--resume` everywhere, journals), to
    kill one and start it again."""

    def __init__(self, world: str = "small-office", targets: str = "task-1", minutes: float = 2.0,
                 run_id: str = "drill", out: Path | None = None, rejoin_s: float = 20.0, rrd: bool = False,
                 record: bool = True, extra: list[str] | None = None):
        out = Path(out or tempfile.mkdtemp(prefix="semaforr-drill-"))
        super().__init__(Plan(world, targets, run_id, config_args=["--set", f"bus.rejoin_timeout_s={rejoin_s:g}",
                                                                   *(extra or [])],
                              minutes=minutes, out=out, rrd=rrd, record=str(out / "run.mcap") if record else "",
                              resume=True))
        self.out, self.run_id = out, run_id

    def step(self) -> int:
        """The simulator's newest step (-1 when it does not answer)."""
        try:
            reply = bus.request(self.session, bus.Keys(self.run_id).sim_stats, b"", 2.0)
            return decode(reply, NodeStats).step
        except (bus.RequestTimeout, RuntimeError):
            return -1

    def wait_step(self, step: int, timeout_s: float = 120.0) -> int:
        deadline = time.monotonic() + timeout_s
        while (now := self.step()) < step:
            if time.monotonic() > deadline:
                raise TimeoutError(f"the run did not reach step {step} within {timeout_s:g} s (at {now})")
            time.sleep(0.005)
        return now

    def kill(self, name: str, sig: int = signal.SIGKILL, timeout_s: float = 30.0) -> dict:
        """Send `sig`; return when the loss shows on the bus: the step and how long it took (s)."""
        token = SPECS[name].token
        step = self.step()
        t0 = time.monotonic()
        self.procs[name].send_signal(sig)
        if not self.presence.wait_lost(token, timeout_s):
            raise TimeoutError(f"{name} did not go within {timeout_s:g} s of signal {sig}")
        noticed = time.monotonic() - t0
        self.procs[name].wait(timeout_s)
        self.stop(name)
        return {"service": name, "signal": signal.Signals(sig).name, "step": step, "noticed_s": noticed, "t0": t0}

    def restart(self, name: str, killed: dict, timeout_s: float = 60.0) -> dict:
        """Start `name` again; how long until its token is back and until the run moved on."""
        self.procs[name] = spawn(self.commands[name])
        token = SPECS[name].token
        if not self.presence.wait(token, timeout_s):
            raise TimeoutError(f"{name} did not come back within {timeout_s:g} s")
        back = time.monotonic() - killed["t0"]
        moved = None
        at = self.step()
        deadline = time.monotonic() + timeout_s
        while self.procs["arbiter"].poll() is None and time.monotonic() < deadline:
            if self.step() > at:
                moved = time.monotonic() - killed["t0"]
                break
            time.sleep(0.002)
        return {**{k: v for k, v in killed.items() if k != "t0"}, "back_s": back, "moved_on_s": moved}

    def wait_done(self, timeout_s: float = 300.0) -> dict:
        """Wait for the arbiter's exit; its result (exit code and JSON)."""
        code = self.wait("arbiter", timeout_s)
        path = self.plan.result
        return {"returncode": code, "result": json.loads(path.read_text()) if path.exists() else None}


def bench_faults(world: str = "small-office", targets: str = "task-1", minutes: float = 2.0, progress=print,
                 services=DRILLED, simulator: bool = True, explorer_at: int = 40, travel_at: int = 30) -> dict:
    """Each service killed (SIGKILL) once mid-run and started again, each in its own run; and the
    simulator killed for good. Every figure is measured on the bus from outside."""
    rows = []
    with Drill(world, targets, minutes, run_id="bench-none", record=False) as d:
        base = d.wait_done()["result"]
    for name in services:
        progress(f"{name} ...")
        with Drill(world, targets, minutes, run_id=f"bench-{name}", record=False) as d:
            # the explorer mid-exploration (step `explorer_at`); the others `travel_at` steps into the travel
            d.wait_step(explorer_at if name == "explorer" else _travel_step(d) + travel_at)
            killed = d.kill(name)
            row = d.restart(name, killed)
            done = d.wait_done()
        r = done["result"] or {}
        row["completed"] = done["returncode"] == 0 and r.get("targets_total") == base["targets_total"]
        row["same_trajectory"] = r.get("trajectory_sha256") == base["trajectory_sha256"]
        rows.append(row)
    ends = {}
    if not simulator:
        return {"base": base, "rows": rows, "simulator_killed": ends}
    progress("simulator ...")
    with Drill(world, targets, minutes, run_id="bench-sim", rejoin_s=3.0, record=False) as d:
        d.wait_step(_travel_step(d) + travel_at)
        t0 = time.monotonic()
        d.kill("simulator")
        while len(ends) < len(DRILLED) and time.monotonic() - t0 < 60:
            for name in DRILLED:
                if name not in ends and d.procs[name].poll() is not None:
                    ends[name] = (d.procs[name].returncode, time.monotonic() - t0)
            time.sleep(0.01)
    return {"base": {"targets_reached": base["targets_reached"], "trajectory_sha256": base["trajectory_sha256"]},
            "rows": rows, "simulator_killed": ends}


def _travel_step(d: Drill, timeout_s: float = 120.0) -> int:
    """The first step of travel: once the explorer's token has gone (it exits when done)."""
    deadline = time.monotonic() + timeout_s
    seen = False
    while time.monotonic() < deadline:
        alive = d.presence.is_alive("explorer")
        seen = seen or alive
        if seen and not alive:
            return d.step()
        time.sleep(0.01)
    raise TimeoutError("the explorer did not finish")


def table(out: dict) -> str:
    lines = ["| service killed (SIGKILL) | at step | noticed after | back after (restart, state rebuilt) | "
             "run moving again after | run completed | same trajectory as without the fault |",
             "|---|---|---|---|---|---|---|"]
    for r in out["rows"]:
        moved = f"{r['moved_on_s']:.2f} s" if r["moved_on_s"] is not None else "-"
        lines.append(f"| {r['service']} | {r['step']} | {1000 * r['noticed_s']:.1f} ms | {r['back_s']:.2f} s | "
                     f"{moved} | {'yes' if r['completed'] else 'no'} | {'yes' if r['same_trajectory'] else 'no'} |")
    lines.append("")
    lines.append("| simulator killed for good: service | exit code | exited after |")
    lines.append("|---|---|---|")
    for name, (code, t) in sorted(out["simulator_killed"].items()):
        lines.append(f"| {name} | {code} | {t:.2f} s |")
    return "\n".join(lines)
