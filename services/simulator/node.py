"""The simulator node: a thin Zenoh adapter around `Simulator`, with Rerun logging.

It serves `sim/reset` and `sim/act` as queryables (lock-step: one act -> one new view with the
next step number), publishes every view on `sim/view`, serves its counters on `sim/stats` and
holds a liveliness token on `sim/alive`. A payload that does not decode is logged, counted and
answered with a refusal; the node keeps serving.
"""

from __future__ import annotations

import logging
import threading
import uuid

import numpy as np
import zenoh

from shared import bus
from shared.config import Config
from shared.logging import Recording
from shared.messages import (ActRequest, History, HistoryRequest, MessageError, ResetRequest, SimReply, View,
                             WorldInfo, decode, encode)
from worlds import WorldError, load_world

from .core import ActionRefused, Simulator

log = logging.getLogger("semaforr.simulator")

HISTORY_PAGE = 500  # views per `sim/history` reply (~1.4 MB with 660 beams)


def world_info_of(world) -> WorldInfo:
    return WorldInfo(world.name, *map(float, world.bounds))


class SimulatorNode:
    def __init__(self, config: Config, world: str, run_id: str, recording: Recording | None = None):
        self.config = config
        self.keys = bus.Keys(run_id)
        self.world_spec = world
        self.core = Simulator(load_world(world, config.robot.radius_m), config)
        self.recording = recording or Recording(run_id)
        self.lock = threading.Lock()
        self.counters = bus.Counters()
        self.stopped = threading.Event()
        self.session: zenoh.Session | None = None
        self.episode: list[View] = []  # every view since the last reset, for services that restart
        self.episode_id = ""
        self._log_world()

    # -- lifecycle ----------------------------------------------------------------------------

    def start(self) -> "SimulatorNode":
        self.session = bus.open_session(self.config.bus)
        s, k = self.session, self.keys
        self._pub = s.declare_publisher(k.sim_view, encoding=bus.MSGPACK, express=True,
                                         congestion_control=zenoh.CongestionControl.BLOCK)  # lose no view
        self._world_pub = s.declare_publisher(k.sim_world, encoding=bus.MSGPACK,
                                               congestion_control=zenoh.CongestionControl.BLOCK)
        self._queryables = [
            s.declare_queryable(k.sim_reset, lambda q: self._serve(q, self._on_reset)),
            s.declare_queryable(k.sim_act, lambda q: self._serve(q, self._on_act)),
            s.declare_queryable(k.sim_stats, self._on_stats),
            s.declare_queryable(k.sim_info, self._on_info),
            s.declare_queryable(k.sim_history, lambda q: self._serve(q, self._on_history, self._history_refusal)),
        ]
        self._token = s.liveliness().declare_token(k.sim_alive)
        log.info("simulator serving %s on %s (world %s, %d segments)", k.run_id,
                 self.config.bus.listen or self.config.bus.connect, self.core.world.name,
                 len(self.core.world.segments))
        return self

    def run(self) -> None:
        """Serve until `stop()` (a signal handler calls it)."""
        self.stopped.wait()

    def stop(self) -> None:
        self.stopped.set()

    def close(self) -> None:
        if self.session is not None:
            bus.undeclare_all(self._token, self._queryables, self._pub, self._world_pub)
            self.session.close()
            self.session = None
        self.recording.close()

    # -- handlers -----------------------------------------------------------------------------

    def _serve(self, query: zenoh.Query, handler, refusal=None) -> None:
        refusal = refusal or (lambda error: SimReply(ok=False, error=error))
        with self.lock:
            self.counters.count("received")
            try:
                if query.payload is None:
                    raise MessageError("request", "", "empty payload")
                reply = handler(query.payload.to_bytes())
                self.counters.count("served")
            except MessageError as exc:
                self.counters.count("dropped", str(exc))
                log.warning("dropped a malformed request on %s: %s", query.key_expr, exc)
                reply = refusal(f"malformed request: {exc}")
            except (ActionRefused, WorldError) as exc:
                self.counters.count("refused", str(exc))
                log.warning("refused a request on %s: %s", query.key_expr, exc)
                self.recording.event(f"refused: {exc}", level="WARN")
                reply = refusal(str(exc))
            except Exception as exc:  # a bug must not take the node down mid-run; it is counted
                self.counters.count("refused", f"internal error: {exc!r}")
                log.exception("internal error serving %s", query.key_expr)
                reply = refusal(self.counters.last_error)
            bus.reply(query, reply)

    def _on_reset(self, payload: bytes) -> SimReply:
        req = decode(payload, ResetRequest)
        if req.run_id != self.keys.run_id:
            raise ActionRefused(f"run id {req.run_id!r} is not this node's {self.keys.run_id!r}")
        if req.world and req.world != self.world_spec:
            self.core = Simulator(load_world(req.world, self.config.robot.radius_m), self.config)
            self.world_spec = req.world
            self._log_world()
        view = self.core.reset(req.run_id, req.start, req.seed)
        self.episode = []
        self.episode_id = uuid.uuid4().hex[:12]
        self._world_pub.put(encode(world_info_of(self.core.world)))
        self.recording.event(f"reset: world {self.core.world.name}, seed {req.seed}, start "
                             f"({view.pose.x:.2f}, {view.pose.y:.2f}, {view.pose.theta:.3f})")
        return self._publish(view)

    def _on_act(self, payload: bytes) -> SimReply:
        req = decode(payload, ActRequest)
        if req.run_id != self.keys.run_id:
            raise ActionRefused(f"run id {req.run_id!r} is not this node's {self.keys.run_id!r}")
        return self._publish(self.core.act(req.step, req.action))

    def _on_history(self, payload: bytes) -> History:
        req = decode(payload, HistoryRequest)
        if req.run_id != self.keys.run_id:
            raise ActionRefused(f"run id {req.run_id!r} is not this node's {self.keys.run_id!r}")
        newest = self.episode[-1].step if self.episode else -1
        last = newest if req.last_step < 0 else min(req.last_step, newest)
        first = self.episode[0].step if self.episode else 0
        page = self.episode[max(0, req.first_step - first):max(0, last - first + 1)][:HISTORY_PAGE]
        return History(self.keys.run_id, newest, page, episode=self.episode_id)

    def _history_refusal(self, error: str) -> History:
        return History(self.keys.run_id, -1, ok=False, error=error)

    def _on_info(self, query: zenoh.Query) -> None:
        with self.lock:
            msg = world_info_of(self.core.world)
        bus.reply(query, msg)

    def _on_stats(self, query: zenoh.Query) -> None:
        with self.lock:
            msg = self.counters.stats("simulator")
        bus.reply(query, msg)

    # -- output -------------------------------------------------------------------------------

    def _publish(self, view: View) -> SimReply:
        self._pub.put(encode(view))
        self.episode.append(view)
        self.counters.step = view.step
        self._log_view(view)
        return SimReply(ok=True, view=view)

    def _log_world(self) -> None:
        self.recording.walls(self.core.world.segments)
        self.recording.targets(self.core.world.targets)

    def _log_view(self, view: View) -> None:
        rec = self.recording
        if not rec.enabled:
            return
        rec.set_time(view.step, view.sim_time_s)
        p = view.pose
        rec.robot(p.x, p.y, p.theta, self.core.radius)
        if view.step % self.config.log.scan_every == 0:
            rec.scan(p.x, p.y, p.theta, view.ranges_array().astype(np.float64), view.angles(), view.range_max)
        if view.collided:
            rec.event(f"step {view.step}: {view.action} stopped at contact", level="WARN")
