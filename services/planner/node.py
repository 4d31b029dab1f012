"""The planner node: subscribes to skeleton versions, answers `planner/plan` on the newest one.

During travel the arbiter sends the skeleton it learned on `planner/learned` (a query, so the
planner holds that version before the arbiter's next plan request: no timing involved).

On start it asks the explorer for its newest snapshot (it may have joined late), then follows
`explorer/skeleton`. Malformed requests and updates are logged, counted and dropped.
"""

from __future__ import annotations

import logging

from shared import bus
from shared.config import Config
from shared.messages import PlanRecord, PlanReply, PlanRequest, Point, SkeletonRequest, SkeletonUpdate, encode
from shared.node import Node, Refused

from .core import SkeletonPlanner

log = logging.getLogger("semaforr.planner")


def reply_for(plan) -> PlanReply:
    if plan is None:
        return PlanReply(ok=False, error="no plan: the skeleton is empty or does not connect the two ends")
    return PlanReply(ok=True, skeleton_version=plan.version, waypoints=[Point(x, y) for x, y in plan.waypoints],
                     regions=plan.regions, start_rule=plan.start_rule, target_rule=plan.target_rule,
                     cost_m=plan.cost_m)


class PlannerNode(Node):
    service = "planner"

    def __init__(self, config: Config, run_id: str):
        super().__init__(config, run_id)
        self.core = SkeletonPlanner(config.planner)
        self.held: SkeletonUpdate | None = None  # the newest skeleton taken, served on planner/snapshot

    def start(self) -> "PlannerNode":
        self.open()
        k = self.keys
        self.subscriber(k.explorer_skeleton, lambda sample: self._take(sample.payload.to_bytes()))
        self._plans = self.publisher(k.planner_plans)
        refuse = lambda why: PlanReply(ok=False, error=why)  # noqa: E731
        self.serves(k.planner_plan, PlanRequest, self._on_plan, refuse)
        self.serves(k.planner_learned, SkeletonUpdate, self._on_learned, refuse)
        self.serves(k.planner_snapshot, SkeletonRequest, self._on_snapshot, None)
        self.hold_token()
        self._fetch_snapshot()
        self.watch_simulator()
        return self

    def _fetch_snapshot(self) -> None:
        try:
            payload = bus.request(self.session, self.keys.explorer_snapshot,
                                  encode(SkeletonRequest(self.keys.run_id)), 2.0)
            self._take(payload)
        except (bus.RequestTimeout, RuntimeError) as exc:
            log.info("no skeleton snapshot yet (%s); waiting for updates", exc)

    def _take(self, payload: bytes) -> None:
        msg = self.take(payload, SkeletonUpdate, "skeleton update")
        if msg is not None:
            with self.lock:
                if self._hold(msg):
                    log.info("planning on skeleton version %d (%d regions)", msg.version, len(msg.regions))

    def _hold(self, msg: SkeletonUpdate) -> bool:
        taken = self.core.update(msg)
        if taken:
            self.held = msg
        return taken

    def _on_plan(self, req: PlanRequest) -> PlanReply:
        reply = reply_for(self.core.plan((req.start.x, req.start.y), (req.target.x, req.target.y), *req.legs()))
        self._plans.put(encode(PlanRecord(req, reply)))
        return reply

    def _on_learned(self, msg: SkeletonUpdate) -> PlanReply:
        """The arbiter's skeleton learned during travel: take it, say which version is held."""
        self._hold(msg)
        return PlanReply(ok=True, skeleton_version=self.core.model.version if self.core.model else 0)

    def _on_snapshot(self, req: SkeletonRequest) -> SkeletonUpdate:
        """The skeleton it plans on (explored, then learned in travel): a restarted arbiter takes it."""
        return snapshot_of(req, self.keys.run_id, self.held)


def snapshot_of(req: SkeletonRequest, run_id: str, held: SkeletonUpdate | None) -> SkeletonUpdate:
    """The answer to a `SkeletonRequest` (the explorer's newest skeleton, the planner's): another
    run's request, or nothing held yet, is refused."""
    if req.run_id != run_id:
        raise Refused(f"skeleton_request.run_id: {req.run_id!r} is not this run")
    if held is None:
        raise Refused("skeleton_request: no skeleton held yet")
    return held
