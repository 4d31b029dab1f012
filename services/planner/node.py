"""The planner node: subscribes to skeleton versions, answers `planner/plan` on the newest one.

During travel the arbiter sends the skeleton it learned on `planner/learned` (a query, so the
planner holds that version before the arbiter's next plan request: no timing involved).

On start it asks the explorer for its newest snapshot (it may have joined late), then follows
`explorer/skeleton`. Malformed requests and updates are logged, counted and dropped.
"""

from __future__ import annotations

import logging

import zenoh

from shared import bus
from shared.config import Config
from shared.messages import (MessageError, PlanRecord, PlanReply, PlanRequest, Point, SkeletonRequest,
                             SkeletonUpdate, decode, encode)

from .core import SkeletonPlanner

log = logging.getLogger("semaforr.planner")


def reply_for(plan) -> PlanReply:
    if plan is None:
        return PlanReply(ok=False, error="no plan: the skeleton is empty or does not connect the two ends")
    return PlanReply(ok=True, skeleton_version=plan.version, waypoints=[Point(x, y) for x, y in plan.waypoints],
                     regions=plan.regions, start_rule=plan.start_rule, target_rule=plan.target_rule,
                     cost_m=plan.cost_m)


class PlannerNode(bus.ServingNode):
    node_name = "planner"

    def __init__(self, config: Config, run_id: str):
        super().__init__()
        self.cfg = config
        self.keys = bus.Keys(run_id)
        self.core = SkeletonPlanner(config.planner)
        self.held: SkeletonUpdate | None = None  # the newest skeleton taken, served on planner/snapshot

    def start(self) -> "PlannerNode":
        self.session = s = bus.open_session(self.cfg.bus)
        k = self.keys
        self._sub = s.declare_subscriber(k.explorer_skeleton, self._on_skeleton)
        self._plans = s.declare_publisher(k.planner_plans, encoding=bus.MSGPACK,
                                          congestion_control=zenoh.CongestionControl.BLOCK)
        self._queryables = [s.declare_queryable(k.planner_plan, self._on_plan),
                            s.declare_queryable(k.planner_stats, self._on_stats),
                            s.declare_queryable(k.planner_learned, self._on_learned),
                            s.declare_queryable(k.planner_snapshot, self._on_snapshot)]
        self._token = s.liveliness().declare_token(k.planner_alive)
        self._fetch_snapshot()
        self.watch_simulator(k.run_id, self.cfg.bus.rejoin_timeout_s)
        return self

    def _fetch_snapshot(self) -> None:
        try:
            payload = bus.request(self.session, self.keys.explorer_snapshot,
                                  encode(SkeletonRequest(self.keys.run_id)), 2.0)
            self._take(payload)
        except (bus.RequestTimeout, RuntimeError) as exc:
            log.info("no skeleton snapshot yet (%s); waiting for updates", exc)

    def _take(self, payload: bytes) -> None:
        with self.lock:
            try:
                msg = decode(payload, SkeletonUpdate)
                if self._hold(msg):
                    log.info("planning on skeleton version %d (%d regions)", msg.version, len(msg.regions))
            except MessageError as exc:
                self.counters.count("dropped", str(exc))
                log.warning("dropped a malformed skeleton update: %s", exc)

    def _hold(self, msg: SkeletonUpdate) -> bool:
        taken = self.core.update(msg)
        if taken:
            self.held = msg
        return taken

    def _on_skeleton(self, sample: zenoh.Sample) -> None:
        self._take(sample.payload.to_bytes())

    def _on_plan(self, query: zenoh.Query) -> None:
        with self.lock:
            self.counters.count("received")
            try:
                req = decode(query.payload.to_bytes() if query.payload is not None else b"", PlanRequest)
                reply = reply_for(self.core.plan((req.start.x, req.start.y), (req.target.x, req.target.y)))
                self.counters.count("served")
                self._plans.put(encode(PlanRecord(req, reply)))
            except MessageError as exc:
                self.counters.count("dropped", str(exc))
                log.warning("dropped a malformed plan request: %s", exc)
                reply = PlanReply(ok=False, error=f"malformed request: {exc}")
        bus.reply(query, reply)

    def _on_learned(self, query: zenoh.Query) -> None:
        """The arbiter's skeleton learned during travel: take it, say which version is held."""
        with self.lock:
            self.counters.count("received")
            try:
                msg = decode(query.payload.to_bytes() if query.payload is not None else b"", SkeletonUpdate)
                self._hold(msg)
                self.counters.count("served")
                reply = PlanReply(ok=True, skeleton_version=self.core.model.version if self.core.model else 0)
            except MessageError as exc:
                self.counters.count("dropped", str(exc))
                log.warning("dropped a malformed learned skeleton: %s", exc)
                reply = PlanReply(ok=False, error=f"malformed skeleton: {exc}")
        bus.reply(query, reply)

    def _on_snapshot(self, query: zenoh.Query) -> None:
        """The skeleton it plans on (explored, then learned in travel): a restarted arbiter takes it."""
        bus.serve_snapshot(query, self.lock, self.counters, self.keys.run_id, self.held)

    def entities(self) -> list:
        return [self._token, self._queryables, self._sub, self._plans]
