"""The robot service's pure core: a ROS 2 robot's scans and poses in, our views out, and each
discrete action driven closed-loop on the pose as a stream of velocity commands. No I/O: the
node hands it decoded samples with their times and asks it, at the command rate, what to
command (`Drive.command(now)`), so every rule here is tested with plain calls.

- **Views.** A view is the newest scan and the newest pose, both fresh (`robot.scan_stale_s`,
  `robot.pose_stale_s`: time since they arrived) and stamped at most `robot.pose_scan_skew_s`
  apart (the robot's own clock). Stale data is refused with a one-line `RobotRefused`. The scan
  must be the configured laser (`check_laser`): a robot with another beam count, increment or
  range gets a refusal that names the `--set`s that make the config follow it; nothing is
  resampled. Ranges keep their beams; a beam with no return (inf, NaN, above range_max, REP-117)
  reports range_max, as every view's no-return beam does, -inf (too close) reports range_min.
- **Pose.** From /odom the pose is anchored at the first reset: the robot is where the world's
  start (or `--start`) says, and the odometry frame is laid on the world there. From /tf
  (map -> base_link, a localiser running) it is taken as it is.
- **Actions.** forward d: a trapezoidal speed profile on the distance travelled along the
  heading the move began with (`robot.max_linear_speed_m_s`, `robot.max_linear_accel_m_s2`),
  braking to end within `robot.position_tolerance_m`; left/right theta the same on the heading
  turned; pause: the next scan. A forward move stops at once when the newest scan puts an
  obstruction within `robot.stop_margin_m` of the body's edge ahead (less what the robot has
  travelled since that scan), and the view then says `collided`; so does a move cut short by
  `robot.action_timeout_s` or by stale data (the watchdog). Between actions the command is zero.
- **Time.** A view's `sim_time_s` is the robot's clock since the reset's scan: on a robot the
  time is real, so runs are not bit-identical, but every decision still answers one step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.config import Config
from shared.geometry import wrap_angle
from shared.messages import Action, Pose, View
from shared.perception import running_median


class RobotRefused(ValueError):
    """An action, a reset or a view the robot service will not make; the message is one line."""


@dataclass(frozen=True)
class Scan:
    """What a view needs of a sensor_msgs/LaserScan: its stamp (the robot's clock, s), when it
    arrived (ours, s), its geometry and its ranges as the robot sent them."""

    stamp_s: float
    received_s: float
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: np.ndarray


@dataclass(frozen=True)
class PoseSample:
    """A pose of base_link (odom or map frame, REP-105), stamped by the robot, and when it arrived."""

    stamp_s: float
    received_s: float
    x: float
    y: float
    theta: float


def compose(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float, float]:
    """The planar transform a then b (a: parent <- middle, b: middle <- child)."""
    ax, ay, ath = a
    bx, by, bth = b
    c, s = math.cos(ath), math.sin(ath)
    return ax + c * bx - s * by, ay + s * bx + c * by, wrap_angle(ath + bth)


def inverse(a: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, th = a
    c, s = math.cos(th), math.sin(th)
    return -(c * x + s * y), s * x - c * y, wrap_angle(-th)


class TfTree:
    """The newest planar transform of each child frame (from tf2_msgs/TFMessage), and the chain
    from one frame down to another (map -> odom -> base_link)."""

    def __init__(self):
        self.edges: dict[str, tuple[str, tuple[float, float, float], float]] = {}

    def add(self, parent: str, child: str, x: float, y: float, yaw: float, stamp_s: float) -> None:
        self.edges[child.lstrip("/")] = (parent.lstrip("/"), (x, y, yaw), stamp_s)

    def lookup(self, parent: str, child: str) -> tuple[tuple[float, float, float], float] | None:
        """parent <- child and the oldest stamp along the chain, or None when they are not linked."""
        parent, frame = parent.lstrip("/"), child.lstrip("/")
        t, stamp = (0.0, 0.0, 0.0), math.inf
        for _ in range(len(self.edges) + 1):
            if frame == parent:
                return t, (stamp if math.isfinite(stamp) else 0.0)
            if frame not in self.edges:
                return None
            up, edge, s = self.edges[frame]
            t, stamp, frame = compose(edge, t), min(stamp, s), up
        return None


def check_laser(scan: Scan, config: Config) -> None:
    """The scan must be the configured laser (the explorer, the advisors and the arbiter all read
    `laser`): refuse it otherwise, naming the `--set`s that make the config follow the robot."""
    las = config.laser
    n = int(np.asarray(scan.ranges).size)
    centred = -(n - 1) / 2 * scan.angle_increment
    follow = (f"--set laser.beams={n} --set laser.angle_increment_rad={scan.angle_increment!r} "
              f"--set laser.range_min_m={scan.range_min!r} --set laser.range_max_m={scan.range_max!r}")
    if n == 0 or scan.angle_increment <= 0 or not scan.range_max > scan.range_min >= 0:
        raise RobotRefused(f"the robot's scan has {n} beams, increment {scan.angle_increment:g} rad, ranges "
                           f"{scan.range_min:g}..{scan.range_max:g} m: not a laser a view can hold")
    if abs(scan.angle_min - centred) > scan.angle_increment / 2:
        raise RobotRefused(f"the robot's scan starts at {scan.angle_min:.4f} rad, not centred on the heading "
                           f"({centred:.4f} rad for {n} beams): the laser model is centred; publish a centred scan "
                           f"(a laser filter) or mount the laser facing forward")
    if (n != las.beams or not math.isclose(scan.angle_increment, las.angle_increment_rad, rel_tol=1e-4)
            or not math.isclose(scan.range_max, las.range_max_m, rel_tol=1e-4)
            or abs(scan.range_min - las.range_min_m) > 1e-4):
        raise RobotRefused(f"the robot's laser ({n} beams every {scan.angle_increment:.6g} rad, "
                           f"{scan.range_min:g}..{scan.range_max:g} m) is not the configured one ({las.beams} "
                           f"beams every {las.angle_increment_rad:.6g} rad, {las.range_min_m:g}..{las.range_max_m:g}"
                           f" m): run every service with {follow}")


def view_ranges(scan: Scan) -> np.ndarray:
    """The scan's ranges as a view holds them (float32, one per beam, no resampling): no return
    (inf, NaN, above range_max, or a finite reading below range_min) -> range_max; -inf -> range_min."""
    r = np.asarray(scan.ranges, dtype=np.float64)
    out = np.where(np.isfinite(r) & (r >= scan.range_min) & (r <= scan.range_max), r, scan.range_max)
    out = np.where(np.isneginf(r), scan.range_min, out)
    return out.astype("<f4")


def clearance_ahead(scan: Scan, radius_m: float) -> float:
    """How far the body (a disc of `radius_m` at the laser) can move straight ahead before it
    touches the nearest point the scan returned, metres (inf: nothing in its way). Each beam is
    read as the median of it and its neighbours (`shared.perception.running_median`, as the
    advisors read a noisy view): one noisy or spurious beam does not stop a move, a wall does."""
    r = running_median(view_ranges(scan))
    a = scan.angle_min + scan.angle_increment * np.arange(r.size)
    returned = r < scan.range_max
    x, y = r * np.cos(a), r * np.sin(a)
    inside = returned & (x > 0) & (np.abs(y) < radius_m)
    if not inside.any():
        return math.inf
    return float(np.min(x[inside] - np.sqrt(radius_m ** 2 - y[inside] ** 2)))


@dataclass
class Motion:
    """One action under way: what it must do, what it has done (odometry), and how it ended."""

    action: Action
    began_s: float
    goal: float  # metres along the start heading, or radians turned (signed: left +)
    start: PoseSample
    done_s: float | None = None
    cut_short: bool = False
    why: str = ""
    progress: float = 0.0  # metres along the start heading, or radians turned
    last_theta: float = 0.0
    progress_at_scan: float = 0.0  # progress when the newest scan arrived


def check_timeouts(config: Config) -> None:
    """An action and its wait for fresh data must end before the client's request gives up
    (`bus.request_timeout_s`), or the client ends a run the robot is still driving. A ConfigError
    (one line) otherwise; checked by the robot service only, the simulator never waits."""
    from shared.config import ConfigError

    r, limit = config.robot, config.bus.request_timeout_s
    if r.action_timeout_s + r.stale_wait_s > limit:
        raise ConfigError(f"robot.action_timeout_s + robot.stale_wait_s: must be <= bus.request_timeout_s "
                          f"({limit:g} s; a client gives up on an action then), got {r.action_timeout_s:g} + "
                          f"{r.stale_wait_s:g}")


class Drive:
    """One robot, lock-step: `reset` gives view 0, `begin` starts the action that answers the
    current view, `command` is asked at the command rate for (forward m/s, turn rad/s), and once
    `ready` the action's view is `finish`ed, numbered one higher."""

    def __init__(self, config: Config, start: Pose, anchored: bool = True):
        check_timeouts(config)
        self.cfg = config
        self.start = start
        self.anchored = anchored  # odometry: laid on the world at the first reset; /tf map: as it is
        self.anchor: tuple[float, float, float] | None = None if anchored else (0.0, 0.0, 0.0)
        self.scan: Scan | None = None
        self.pose: PoseSample | None = None
        self.run_id = ""
        self.step = -1
        self.t0: float | None = None
        self.sim_time_s = 0.0
        self.motion: Motion | None = None
        self.v = 0.0
        self.w = 0.0

    # -- samples --------------------------------------------------------------------------------

    def observe_scan(self, scan: Scan) -> None:
        self.scan = scan
        if self.motion is not None:
            self.motion.progress_at_scan = self.motion.progress

    def observe_pose(self, pose: PoseSample) -> None:
        self.pose = pose
        m = self.motion
        if m is not None and m.done_s is None:
            if m.action.kind == "forward":
                th = m.start.theta
                m.progress = math.cos(th) * (pose.x - m.start.x) + math.sin(th) * (pose.y - m.start.y)
            elif m.action.kind in ("left", "right"):
                m.progress += wrap_angle(pose.theta - m.last_theta)
                m.last_theta = pose.theta

    def stale(self, now: float) -> str:
        """Why the data cannot make a view now ('' when it can)."""
        r = self.cfg.robot
        if self.scan is None:
            return "no scan from the robot yet"
        if self.pose is None:
            return "no pose from the robot yet"
        if now - self.scan.received_s > r.scan_stale_s:
            return (f"the newest scan from the robot is {now - self.scan.received_s:.2f} s old "
                    f"(robot.scan_stale_s {r.scan_stale_s:g} s)")
        if now - self.pose.received_s > r.pose_stale_s:
            return (f"the newest pose from the robot is {now - self.pose.received_s:.2f} s old "
                    f"(robot.pose_stale_s {r.pose_stale_s:g} s)")
        skew = abs(self.scan.stamp_s - self.pose.stamp_s)
        if skew > r.pose_scan_skew_s:
            return (f"the robot's pose and scan are stamped {skew:.3f} s apart "
                    f"(robot.pose_scan_skew_s {r.pose_scan_skew_s:g} s)")
        return ""

    # -- lock-step ------------------------------------------------------------------------------

    def reset(self, run_id: str, now: float) -> View:
        if self.motion is not None:
            raise RobotRefused("an action is under way: reset after it")
        why = self.stale(now)
        if why:
            raise RobotRefused(why)
        check_laser(self.scan, self.cfg)
        if self.anchor is None:
            s, p = self.start, self.pose
            self.anchor = compose((s.x, s.y, s.theta), inverse((p.x, p.y, p.theta)))
        self.run_id, self.step = run_id, 0
        self.t0, self.sim_time_s = self.scan.stamp_s, 0.0
        return self._view(None, False)

    def check_action(self, action: Action) -> None:
        sizes = {"forward": self.cfg.actions.forward_m, "left": self.cfg.actions.rotate_rad,
                 "right": self.cfg.actions.rotate_rad, "pause": [0.0]}[action.kind]
        if not 0 <= action.size < len(sizes):
            raise RobotRefused(f"action {action.kind} size {action.size} is outside the action set "
                               f"({action.kind} has sizes 0..{len(sizes) - 1})")

    def begin(self, step: int, action: Action, now: float) -> None:
        if self.step < 0:
            raise RobotRefused("no run: reset first")
        if self.motion is not None:
            raise RobotRefused(f"an action is under way ({self.motion.action}); one at a time")
        if step != self.step:
            raise RobotRefused(f"step {step} does not answer the current view {self.step} (lock-step)")
        self.check_action(action)
        why = self.stale(now)
        if why:
            raise RobotRefused(why)
        goal = 0.0
        if action.kind == "forward":
            goal = self.cfg.actions.forward_m[action.size]
        elif action.kind in ("left", "right"):
            goal = self.cfg.actions.rotate_rad[action.size] * (1.0 if action.kind == "left" else -1.0)
        self.motion = Motion(action, now, goal, self.pose, last_theta=self.pose.theta)
        if action.kind == "pause":
            self.motion.done_s = now

    def command(self, now: float) -> tuple[float, float]:
        """(forward m/s, turn rad/s) to publish now; zero between actions and once one is done."""
        m = self.motion
        if m is None or m.done_s is not None:
            self.v = self.w = 0.0
            return 0.0, 0.0
        r = self.cfg.robot
        why = self.stale(now)
        if why:
            return self._stop(now, f"watchdog: {why}")
        if now - m.began_s > r.action_timeout_s:
            return self._stop(now, f"not done within robot.action_timeout_s {r.action_timeout_s:g} s")
        dt = 1.0 / r.command_rate_hz
        since_pose = max(0.0, now - self.pose.received_s)
        if m.action.kind == "forward":
            done = m.progress + self.v * since_pose  # odometry, carried forward by the speed commanded
            remaining = m.goal - done
            if remaining <= r.position_tolerance_m:
                return self._stop(now)
            clear = clearance_ahead(self.scan, self.cfg.robot.radius_m) - max(0.0, done - m.progress_at_scan)
            if clear <= r.stop_margin_m:
                return self._stop(now, f"obstruction {max(clear, 0.0):.3f} m ahead of the body", cut=True)
            a = r.max_linear_accel_m_s2
            v = min(r.max_linear_speed_m_s, math.sqrt(2 * a * remaining), math.sqrt(2 * a * (clear - r.stop_margin_m)),
                    self.v + a * dt)
            self.v, self.w = v, 0.0
            return v, 0.0
        done = m.progress + self.w * since_pose
        remaining = abs(m.goal) - math.copysign(1.0, m.goal) * done
        if remaining <= r.heading_tolerance_rad:
            return self._stop(now)
        a = r.max_angular_accel_rad_s2
        w = min(r.max_angular_speed_rad_s, math.sqrt(2 * a * remaining), abs(self.w) + a * dt)
        self.v, self.w = 0.0, math.copysign(w, m.goal)
        return 0.0, self.w

    def _stop(self, now: float, why: str = "", cut: bool | None = None) -> tuple[float, float]:
        m = self.motion
        m.done_s, m.why = now, why
        m.cut_short = bool(why) if cut is None else cut
        self.v = self.w = 0.0
        return 0.0, 0.0

    @property
    def busy(self) -> bool:
        return self.motion is not None

    def ready(self, now: float) -> bool:
        """The action is done and a scan and a pose came in after it ended, fresh."""
        m = self.motion
        if m is None or m.done_s is None:
            return False
        return (self.scan.received_s > m.done_s and self.pose.received_s > m.done_s and not self.stale(now))

    def finish(self, now: float) -> View:
        m = self.motion
        if not self.ready(now):
            raise RobotRefused(self.stale(now) or "the action's view is not ready")
        check_laser(self.scan, self.cfg)
        self.motion = None
        self.step += 1
        return self._view(m.action, m.cut_short)

    def abandon(self) -> str:
        """Give up the action under way (its view never came): why it ended, if it said."""
        m, self.motion = self.motion, None
        self.v = self.w = 0.0
        return m.why if m is not None else ""

    # -- views ----------------------------------------------------------------------------------

    def world_pose(self) -> Pose:
        p = self.pose
        x, y, th = compose(self.anchor, (p.x, p.y, p.theta))
        return Pose(float(x), float(y), float(th))

    def _view(self, action: Action | None, collided: bool) -> View:
        s = self.scan
        self.sim_time_s = max(self.sim_time_s, s.stamp_s - self.t0)
        ranges = view_ranges(s)
        return View(run_id=self.run_id, step=self.step, sim_time_s=float(self.sim_time_s), pose=self.world_pose(),
                    angle_min=float(s.angle_min), angle_max=float(s.angle_min + (ranges.size - 1) * s.angle_increment),
                    angle_increment=float(s.angle_increment), range_min=float(s.range_min),
                    range_max=float(s.range_max), ranges=ranges.tobytes(), collided=bool(collided), action=action)
