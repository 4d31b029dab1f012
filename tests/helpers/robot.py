"""Running the whole system against the fake ROS 2 robot (`tests/robot/fake_robot.py`), and
reading back what went over the robot's keys."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from services.launch import Plan, System, child_env, stop
from services.robot.wire import ODOM, SCAN, TWIST, Wire

# five targets along small-office's first hallway (two of them task-1's), a short walk from the start:
# the robot runs in real time, and a run must take seconds
FIVE = [(13.5, 6.2), (16.426, 6.002), (19.5, 6.3), (10.5, 5.8), (8.709, 6.13)]

# the fake robot is kinematic: the limits of a quick base keep a real-time run short; and on a
# loaded machine a process may stall for a second or two: an action waits that long for fresh data
QUICK = ["robot.max_linear_speed_m_s=3.0", "robot.max_linear_accel_m_s2=6.0", "robot.max_angular_speed_rad_s=4.0",
         "robot.max_angular_accel_rad_s2=15.0", "bus.request_timeout_s=30", "robot.stale_wait_s=10"]

NOISE = ["laser.range_noise_m=0.03", "laser.range_noise_per_m=0.005", "laser.dropout_prob=0.01"]


@dataclass
class Captured:
    """Every sample seen on the robot's keys: (key, payload, attachment or None, arrival s)."""

    samples: list[tuple[str, bytes, bytes | None, float]] = field(default_factory=list)
    tokens: set[str] = field(default_factory=set)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def on_sample(self, sample) -> None:
        att = sample.attachment
        with self.lock:
            self.samples.append((str(sample.key_expr), sample.payload.to_bytes(),
                                 None if att is None else att.to_bytes(), time.monotonic()))

    def on_token(self, sample) -> None:
        with self.lock:
            self.tokens.add(str(sample.key_expr))

    def of(self, key: str) -> list[tuple[str, bytes, bytes | None, float]]:
        with self.lock:
            return [s for s in self.samples if s[0] == key]


def robot_keys(mode: str) -> dict[str, str]:
    w = Wire(mode)
    return {SCAN: w.key("scan", SCAN), ODOM: w.key("odom", ODOM), TWIST: w.key("cmd_vel", TWIST)}


# odometry drift of a base with a gyro fused in: a wheel-scale error drawn per run (std 0.5%) and
# heading noise of 0.003 rad per sqrt(m + rad) moved
DRIFT = ("0.005", "0.003")


def start_fake_robot(endpoint: str, mode: str, seed: int = 0, noise: bool = False, extra=(),
                     drift: tuple[str, str] = DRIFT) -> subprocess.Popen:
    argv = [sys.executable, "-m", "tests.robot.fake_robot", "--connect", endpoint, "--mode", mode, "--seed", str(seed)]
    if noise:
        argv += ["--odom-scale-error", drift[0], "--odom-heading-noise", drift[1],
                 *[a for s in NOISE for a in ("--set", s)]]
    return subprocess.Popen([*argv, *extra], env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


class RobotRun:
    """The five services with `semaforr robot` in the simulator's slot, and the fake robot, over
    Zenoh on loopback; this process watches the robot's keys (and, rmw, the ROS 2 graph's tokens)."""

    def __init__(self, tmp_path: Path, mode: str, seed: int = 0, noise: bool = False, minutes: float = 0.15,
                 sets=(), run_id: str = "", drift: tuple[str, str] = DRIFT):
        targets = tmp_path / "five.conf"
        targets.write_text("".join(f"{x} {y}\n" for x, y in FIVE))
        config = [a for s in [*QUICK, *(NOISE if noise else []), *sets] for a in ("--set", s)]
        self.plan = Plan("small-office", str(targets), run_id or f"robot-{mode}-{seed}", config_args=config,
                         seed=seed, minutes=minutes, robot=["--ros2", mode], out=tmp_path / "run")
        self.mode, self.seed, self.noise, self.drift = mode, seed, noise, drift
        self.system = System(self.plan)
        self.captured = Captured()
        self.fake: subprocess.Popen | None = None
        self._subs = []

    def start(self) -> "RobotRun":
        self.system.start(hold=("explorer",))
        s = self.system.session
        for key in robot_keys(self.mode).values():
            self._subs.append(s.declare_subscriber(key, self.captured.on_sample))
        self._subs.append(s.liveliness().declare_subscriber("@ros2_lv/**", self.captured.on_token, history=True))
        self.fake = start_fake_robot(self.plan.endpoint, self.mode, self.seed, self.noise, drift=self.drift)
        # the explorer's first reset waits `robot.stale_wait_s` for the robot's data: start it once
        # the fake robot publishes, not while its interpreter is still importing
        keys = robot_keys(self.mode)
        deadline = time.monotonic() + 60.0
        while not (self.captured.of(keys[SCAN]) and self.captured.of(keys[ODOM])):
            if self.fake.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"the fake robot published no scan and odometry: {self.fake.poll()}")
            time.sleep(0.05)
        self.system.start_service("explorer")
        return self

    def result(self, timeout_s: float = 240.0) -> dict:
        import json

        # an explorer that ended early (its one line says why) leaves the arbiter waiting for a
        # skeleton: say so at once instead of waiting out the timeout
        deadline = time.monotonic() + timeout_s
        explorer = self.system.procs["explorer"]
        while self.system.procs["arbiter"].poll() is None:
            if explorer.poll() not in (None, 0):
                raise AssertionError(f"the explorer ended with {explorer.poll()}: {self.system.stop('explorer')}")
            if time.monotonic() > deadline:
                raise TimeoutError(f"the arbiter did not finish within {timeout_s:g} s")
            time.sleep(0.2)
        code = self.system.wait("arbiter", 1.0)
        assert code == 0, self.system.stop("arbiter")
        return json.loads(self.plan.result.read_text())

    def close(self) -> dict[str, str]:
        for sub in self._subs:
            sub.undeclare()
        self._subs = []
        outs = {}
        if self.fake is not None and self.fake.poll() is None:
            self.fake.terminate()
            outs["fake"] = self.fake.communicate(timeout=10)[0]
        outs.update(self.system.close())
        return outs

    def __enter__(self) -> "RobotRun":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


def stop_all(*procs) -> None:
    for p in procs:
        stop(p)
