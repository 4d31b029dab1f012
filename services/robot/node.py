"""The robot node: a thin Zenoh adapter around `Drive`, in the simulator's place.

It serves `sim/reset`, `sim/act`, `sim/info`, `sim/history` and `sim/stats`, publishes every
view on `sim/view` (and the footprint on `sim/world`) and holds `sim/alive`, exactly as the
simulator does, so the explorer, the planner, the advisors and the arbiter run unchanged. On the
robot's side it follows the scan and the pose (/odom, or /tf) as CDR samples on the robot's keys
(`wire.Wire`: zenoh-bridge-ros2dds or rmw_zenoh) and publishes geometry_msgs/Twist on /cmd_vel at
`robot.command_rate_hz`, zero between actions. In rmw mode every sample it sends carries
rmw_zenoh's attachment, samples without one are dropped (as rmw_zenoh drops them), and it holds
the liveliness tokens of a node `semaforr_robot` with its publisher and subscriptions.

`sim/reset` and `sim/act` are answered on a thread of the node's own (a query waits while its
action runs, and Zenoh's callback threads must stay free to bring the robot's samples in).
"""

from __future__ import annotations

import logging
import os
import queue
import threading
import time
import uuid

import numpy as np
import zenoh

from services.recorder import ros2
from services.simulator.node import history_of, world_info_of
from shared.config import Config
from shared.logging import Recording
from shared.messages import ActRequest, History, HistoryRequest, Pose, ResetRequest, SimReply, View, encode
from shared.node import Node
from worlds import load_world

from .core import Drive, PoseSample, RobotRefused, Scan, TfTree
from .wire import ODOM, SCAN, TF, TWIST, Wire, attachment, parse_attachment

log = logging.getLogger("semaforr.robot")

NODE_NAME = "semaforr_robot"


class RobotNode(Node):
    service = "simulator"  # it owns the simulator's keys

    def __init__(self, config: Config, world: str, run_id: str, wire: Wire, pose_source: str = "odom",
                 topics: dict[str, str] | None = None, map_frame: str = "map", base_frame: str = "base_link",
                 recording: Recording | None = None):
        super().__init__(config, run_id)
        if pose_source not in ("odom", "tf"):
            raise ValueError(f"--pose {pose_source!r}: expected odom or tf")
        self.world = load_world(world, config.robot.radius_m, config.sim.start)
        s = self.world.start
        self.drive = Drive(config, Pose(s.x, s.y, s.theta), anchored=pose_source == "odom")
        self.wire = wire
        self.pose_source = pose_source
        self.topics = {"scan": "scan", "odom": "odom", "tf": "tf", "cmd_vel": "cmd_vel", **(topics or {})}
        self.map_frame, self.base_frame = map_frame, base_frame
        self.tf = TfTree()
        self.recording = recording or Recording(run_id)
        self.cond = threading.Condition()  # guards the drive; notified by every sample and command
        self.episode: list[View] = []
        self.episode_id = ""
        self.gid = os.urandom(16)
        self.sequence = 0
        self.commands_sent = 0
        self.last_motion_s = -1.0  # when a non-zero command last went out (our clock)
        self._threads: list[threading.Thread] = []
        self.recording.walls(self.world.segments)

    # -- declaring --------------------------------------------------------------------------------

    def start(self) -> "RobotNode":
        self.open()
        k, w, t = self.keys, self.wire, self.topics
        self._pub = self.publisher(k.sim_view, express=True)
        self._world_pub = self.publisher(k.sim_world)
        self.serves(k.sim_info, None, lambda _: world_info_of(self.world), None)
        self.serves(k.sim_history, HistoryRequest, self._on_history,
                    lambda why: History(self.keys.run_id, -1, ok=False, error=why), (RobotRefused,))
        self.serves_seen()
        refuse = lambda why: SimReply(ok=False, error=why)  # noqa: E731
        for key, cls, handler in ((k.sim_reset, ResetRequest, self._on_reset), (k.sim_act, ActRequest, self._on_act)):
            inbox: queue.Queue = queue.Queue()  # answered on a thread of ours, in order
            self.queryable(key, inbox.put)
            self._spawn(self._serve_inbox, inbox, cls, handler, refuse)
        self.scan_key = w.key(t["scan"], SCAN)
        self.subscriber(self.scan_key, self._on_scan)
        if self.pose_source == "odom":
            self.pose_key = w.key(t["odom"], ODOM)
            self.subscriber(self.pose_key, self._on_odom)
        else:
            self.pose_key = w.key(t["tf"], TF)
            self.subscriber(self.pose_key, self._on_tf)
        self.cmd_key = w.key(t["cmd_vel"], TWIST)
        self._cmd = self.keep(self.session.declare_publisher(self.cmd_key, express=True))
        if w.mode == "rmw":
            self._rmw_tokens()
        self._spawn(self._control)
        self.hold_token()
        log.info("robot serving %s on %s: %s mode, scan %s, pose %s, commands %s", k.run_id,
                 self.cfg.bus.listen or self.cfg.bus.connect, w.mode, self.scan_key, self.pose_key, self.cmd_key)
        return self

    def _rmw_tokens(self) -> None:
        zid = str(self.session.zid())
        w, t = self.wire, self.topics
        tokens = [w.node_token(zid, 0, NODE_NAME),
                  w.entity_token(zid, 0, 1, "MS", NODE_NAME, t["scan"], SCAN),
                  w.entity_token(zid, 0, 2, "MS", NODE_NAME, t["odom"] if self.pose_source == "odom" else t["tf"],
                                 ODOM if self.pose_source == "odom" else TF),
                  w.entity_token(zid, 0, 3, "MP", NODE_NAME, t["cmd_vel"], TWIST)]
        for token in tokens:
            self.hold_token(token)

    def _spawn(self, target, *args) -> None:
        th = threading.Thread(target=target, args=args, daemon=True)
        th.start()
        self._threads.append(th)

    def close(self) -> None:
        self.stopped.set()
        with self.cond:
            self.cond.notify_all()
        for th in self._threads:  # the control loop puts on a publisher that is about to go
            th.join(timeout=2.0)
        if self.session is not None:
            self._send(0.0, 0.0)  # a last zero on the way out
        super().close()
        self.recording.close()

    # -- the robot's samples -------------------------------------------------------------------

    def _sample(self, sample: zenoh.Sample, typename: str):
        """The decoded CDR message of a robot sample, or None (counted as dropped)."""
        try:
            if self.wire.mode == "rmw":
                att = sample.attachment
                parse_attachment(None if att is None else att.to_bytes())
            return ros2.deserialize(sample.payload.to_bytes(), typename)
        except Exception as exc:  # a WireError, or any of the several types rosbags raises for bad CDR
            self.count("dropped", f"{sample.key_expr}: {exc}")
            log.warning("robot: dropped a sample on %s: %s", sample.key_expr, exc)
            return None

    def _on_scan(self, sample: zenoh.Sample) -> None:
        msg = self._sample(sample, SCAN)
        if msg is None:
            return
        scan = Scan(ros2.seconds(msg.header.stamp), time.monotonic(), float(msg.angle_min),
                    float(msg.angle_increment), float(msg.range_min), float(msg.range_max),
                    np.asarray(msg.ranges, dtype=np.float32))
        with self.cond:
            self.drive.observe_scan(scan)
            self.cond.notify_all()

    def _on_odom(self, sample: zenoh.Sample) -> None:
        msg = self._sample(sample, ODOM)
        if msg is None:
            return
        p = msg.pose.pose
        self._pose(PoseSample(ros2.seconds(msg.header.stamp), time.monotonic(), float(p.position.x),
                              float(p.position.y), ros2.yaw_of(p.orientation)))

    def _on_tf(self, sample: zenoh.Sample) -> None:
        msg = self._sample(sample, TF)
        if msg is None:
            return
        for t in msg.transforms:
            tr = t.transform
            self.tf.add(t.header.frame_id, t.child_frame_id, float(tr.translation.x), float(tr.translation.y),
                        ros2.yaw_of(tr.rotation), ros2.seconds(t.header.stamp))
        found = self.tf.lookup(self.map_frame, self.base_frame)
        if found is not None:
            (x, y, th), stamp = found
            self._pose(PoseSample(stamp, time.monotonic(), x, y, th))

    def _pose(self, pose: PoseSample) -> None:
        with self.cond:
            self.drive.observe_pose(pose)
            self.cond.notify_all()

    # -- commanding ------------------------------------------------------------------------------

    def _control(self) -> None:
        """At the command rate: what the drive says, on /cmd_vel (zero between actions)."""
        period = 1.0 / self.cfg.robot.command_rate_hz
        due = time.monotonic()
        while not self.stopped.is_set():
            with self.cond:
                v, w = self.drive.command(time.monotonic())
                self.cond.notify_all()
            self._send(v, w)
            due += period
            pause = due - time.monotonic()
            if pause < 0:  # late (a busy machine): keep the rate from now on, do not burst
                due, pause = time.monotonic(), 0.0
            self.stopped.wait(pause)

    def _send(self, v: float, w: float) -> None:
        payload = ros2.serialize(ros2.twist(v, w), TWIST)
        if v != 0.0 or w != 0.0:
            self.last_motion_s = time.monotonic()
        if self.wire.mode == "rmw":
            self.sequence += 1
            self._cmd.put(payload, attachment=attachment(self.sequence, time.time_ns(), self.gid))
        else:
            self._cmd.put(payload)
        self.commands_sent += 1

    # -- lock-step -------------------------------------------------------------------------------

    def _serve_inbox(self, inbox: queue.Queue, cls, handler, refuse) -> None:
        while not self.stopped.is_set():
            try:
                query = inbox.get(timeout=0.2)
            except queue.Empty:
                continue
            self.answer(query, cls, handler, refuse, (RobotRefused,), locked=False)

    def _check_run(self, run_id: str) -> None:
        if run_id != self.keys.run_id:
            raise RobotRefused(f"run id {run_id!r} is not this node's {self.keys.run_id!r}")

    def _wait_fresh(self, deadline: float) -> None:
        """Wait (under the condition) until the data can make a view, or until `deadline`."""
        while self.drive.stale(time.monotonic()) and time.monotonic() < deadline and not self.stopped.is_set():
            self.cond.wait(0.05)

    def _on_reset(self, req: ResetRequest) -> SimReply:
        self._check_run(req.run_id)
        if req.world and req.world != self.world.name and load_world(req.world).name != self.world.name:
            raise RobotRefused(f"a robot cannot change worlds (it is in {self.world.name}, asked for {req.world})")
        with self.cond:
            self._wait_fresh(time.monotonic() + self.cfg.robot.stale_wait_s)
            view = self.drive.reset(req.run_id, time.monotonic())
        self.episode, self.episode_id = [], uuid.uuid4().hex[:12]
        self._world_pub.put(encode(world_info_of(self.world)))
        # a simulator turns a seed's run to a drawn start heading (services.simulator.core.start_heading);
        # a robot stands where it was put, and its odometry is laid on the world's start there
        seeded = f"; seed {req.seed} draws no start heading on a robot" if req.seed else ""
        self.recording.event(f"reset: robot at ({view.pose.x:.2f}, {view.pose.y:.2f}, {view.pose.theta:.3f}){seeded}")
        return self._publish(view)

    def _on_act(self, req: ActRequest) -> SimReply:
        self._check_run(req.run_id)
        r = self.cfg.robot
        with self.cond:
            self._wait_fresh(time.monotonic() + r.stale_wait_s)
            self.drive.begin(req.step, req.action, time.monotonic())
            deadline = time.monotonic() + r.action_timeout_s + r.stale_wait_s + 1.0
            while not self.drive.ready(time.monotonic()):
                m = self.drive.motion
                if m.done_s is not None and time.monotonic() > m.done_s + r.stale_wait_s or \
                        time.monotonic() > deadline or self.stopped.is_set():
                    why = self.drive.stale(time.monotonic()) or "no scan and pose after the action"
                    ended = self.drive.abandon()
                    log.error("robot: step %d (%s) has no view: %s", req.step, req.action, why)
                    raise RobotRefused(f"step {req.step} ({req.action}): {ended or why}; "
                                       f"no fresh data within robot.stale_wait_s {r.stale_wait_s:g} s")
                self.cond.wait(0.05)
            why = self.drive.motion.why
            view = self.drive.finish(time.monotonic())
        if why:
            log.warning("robot: step %d (%s) cut short: %s", req.step, req.action, why)
            self.recording.event(f"step {req.step}: {req.action} cut short: {why}", level="WARN")
        return self._publish(view)

    def _on_history(self, req: HistoryRequest) -> History:
        self._check_run(req.run_id)
        return history_of(self.episode, req, self.keys.run_id, self.episode_id)

    def _publish(self, view: View) -> SimReply:
        self._pub.put(encode(view))
        with self.lock:
            self.episode.append(view)
            self.counters.step = view.step
        rec = self.recording
        if rec.enabled:
            rec.set_time(view.step, view.sim_time_s)
            p = view.pose
            rec.robot(p.x, p.y, p.theta, self.cfg.robot.radius_m)
            if view.step % self.cfg.log.scan_every == 0:
                rec.scan(p.x, p.y, p.theta, view.ranges_array().astype(np.float64), view.angles(), view.range_max)
        return SimReply(ok=True, view=view)
