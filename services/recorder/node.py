"""The recorder and the replayer: thin Zenoh adapters around `shared.bag` and `ReplayScript`.

`RecorderNode` subscribes to everything under `semaforr/<run_id>/**` (samples and liveliness)
and writes it to MCAP, flushing finished chunks twice a second. `ReplayNode` publishes a
recording back, paced by the recorded times (`speed`) or by the services it waits for
(`lockstep`: the next view only once each has taken the last one, read from its `stats`), and
stands in for the simulator and the planner when asked to.
"""

from __future__ import annotations

import logging
import threading
import time

import zenoh

from shared import bus
from shared.node import Node
from shared.bag import BagWriter
from shared.config import Config
from shared.messages import (ActRequest, AdviseReply, AdviseRequest, HistoryRequest, LegsReply, LegsRequest,
                             MessageError, ModelReply, NodeStats, PlanReply, PlanRequest, ResetRequest, SimReply, SkeletonUpdate, SpatialModelUpdate, View,
                             decode)

from .core import Diverged, ReplayScript

log = logging.getLogger("semaforr.recorder")


class RecorderNode(Node):
    service = "recorder"

    def __init__(self, config: Config, run_id: str, out: str, until_result: bool = False):
        super().__init__(config, run_id)
        self.writer = BagWriter(out, run_id, time.time_ns())
        self.until_result = until_result
        self.out = out

    def _take(self, sample: zenoh.Sample, kind: str = "put") -> None:
        ts = sample.timestamp
        published = 0
        if ts is not None:
            published = int(ts.get_time().timestamp() * 1e9)
        key = str(sample.key_expr)
        payload = sample.payload.to_bytes() if kind == "put" else \
            (b"put" if sample.kind == zenoh.SampleKind.PUT else b"delete")
        with self.lock:
            if self.writer.closed:
                return
            self.writer.write(key, payload, str(sample.encoding), time.time_ns(), published, kind)
            self.counters.count("received")
            if kind == "put" and key == self.keys.sim_view:
                self.counters.step = max(self.counters.step, _step_of(payload))
        if kind == "put" and self.until_result and key == self.keys.arbiter_result:
            self.stopped.set()

    def start(self) -> "RecorderNode":
        s = self.open()
        self.subscriber(self.keys.everything, self._take)
        self.keep(s.liveliness().declare_subscriber(self.keys.everything, lambda x: self._take(x, "liveliness"),
                                                    history=True))
        self.hold_token()
        return self

    def run(self) -> None:
        while not self.stopped.wait(0.5):
            with self.lock:
                self.writer.flush()

    def close(self) -> None:
        super().close()
        with self.lock:
            self.writer.close()
        log.info("recorded %d samples to %s", self.writer.count, self.out)


class ReplayNode(Node):
    service = "replay"

    def __init__(self, config: Config, script: ReplayScript, lockstep: bool = False, speed: float = 1.0,
                 wait_for: list[str] = (), wait_s: float = 60.0):
        super().__init__(config, script.run_id)
        self.script = script
        self.lockstep, self.speed = lockstep, speed
        self.wait_for = list(wait_for)
        self.wait_s = wait_s
        self.progress = threading.Condition(self.lock)
        self.published = self.acts = self.plans = 0
        self._pubs: dict[str, zenoh.Publisher] = {}
        self.gone: set[str] = set()  # services waited for that have since finished or died

    # -- standing in ------------------------------------------------------------------------

    def start(self) -> "ReplayNode":
        self.open()
        k = self.keys
        stand_in = {  # what each recorded service answers: (key, request type, handler)
            "sim": [(k.sim_reset, ResetRequest, self._on_reset), (k.sim_act, ActRequest, self._on_act),
                    (k.sim_info, None, lambda _: self.script.info()),
                    (k.sim_history, HistoryRequest, self._on_history)],
            "advisors": [(k.advisors_advise, AdviseRequest, self.script.advise),
                         (k.advisors_legs, LegsRequest, self.script.legs),
                         (k.advisors_learned, SpatialModelUpdate, lambda msg: ModelReply(ok=True, version=msg.version))],
            "planner": [(k.planner_plan, PlanRequest, self._on_plan),
                        (k.planner_learned, SkeletonUpdate, lambda msg: PlanReply(ok=True,
                                                                                  skeleton_version=msg.version))],
        }
        for service, served in stand_in.items():
            if service in self.script.serve:
                for key, request, handler in served:
                    self.serves(key, request, handler, lambda why, key=key: _refusal(key, why), (Diverged,))
                self.queryable(k.stats(service), self.on_stats)
                if service == "sim":
                    self.serves_seen()
                self.hold_token(k.alive(service))
        return self

    def _publisher(self, key: str, encoding: str) -> zenoh.Publisher:
        pub = self._pubs.get(key)
        if pub is None:
            enc = bus.MSGPACK if encoding == "msgpack" else zenoh.Encoding("application/json") \
                if encoding == "json" else zenoh.Encoding.ZENOH_BYTES
            pub = self.keep(self.session.declare_publisher(key, encoding=enc,
                                                           congestion_control=zenoh.CongestionControl.BLOCK))
            self._pubs[key] = pub
        return pub

    def answered(self) -> None:
        self.progress.notify_all()

    def _emit_view(self, step: int):
        view = self.script.views[step]
        sample = self.script.view_samples[step]
        self._publisher(sample.key, sample.encoding).put(sample.payload)
        self.counters.step = max(self.counters.step, step)
        return SimReply(ok=True, view=view)

    def _on_reset(self, req: ResetRequest):
        self.script.reset()
        return self._emit_view(0)

    def _on_act(self, req: ActRequest):
        view = self.script.act(req.step, req.action)
        self.acts += 1
        return self._emit_view(view.step)

    def _on_history(self, req: HistoryRequest):
        return self.script.history(req.first_step, req.last_step)

    def _on_plan(self, req: PlanRequest):
        reply = self.script.plan(req)
        self.plans += 1
        return reply

    # -- publishing the recording -------------------------------------------------------------

    def _stats_step(self, service: str) -> int:
        try:
            reply = bus.request(self.session, self.keys.stats(service), b"", 2.0)
            return decode(reply, NodeStats).step
        except (bus.RequestTimeout, RuntimeError, MessageError):
            return -1

    def _await_taken(self, step: int, republish) -> None:
        """Lock-step: until every service waited for has taken view `step` (its stats say so).
        A view published before a subscriber was known is published again (repeats are dropped)."""
        deadline = time.monotonic() + self.wait_s
        again = time.monotonic() + 2.0
        for service in self.wait_for:
            while self._stats_step(service) < step:
                if self.stopped.is_set() or service in self.gone:
                    return
                now = time.monotonic()
                if now > deadline:
                    raise TimeoutError(f"replay: {service} did not take view {step} within {self.wait_s:g} s")
                if now > again:
                    republish()
                    again = now + 2.0
                time.sleep(0.0005)

    def run(self) -> None:
        k = self.keys
        for service in self.wait_for:
            key = k.alive(service)
            if not bus.wait_for_liveliness(self.session, key, self.wait_s):
                raise TimeoutError(f"replay: nothing alive on {key} after {self.wait_s:g} s")

        def watch(service: str):
            def on_token(sample: zenoh.Sample) -> None:
                (self.gone.add if sample.kind == zenoh.SampleKind.DELETE else self.gone.discard)(service)
            return on_token

        for svc in self.wait_for:
            self.keep(self.session.liveliness().declare_subscriber(k.alive(svc), watch(svc)))
        # no settling: each service declared what it follows before its token, on the link that
        # brought the token here, so this session delivers to it from the first sample on
        t_rec = t_wall = None
        for item in self.script.items:
            if self.stopped.is_set():
                return
            if item.held:
                with self.lock:
                    while self.script.newest < item.step and not self.script.divergences and not self.stopped.is_set():
                        self.progress.wait(0.5)
                    if self.script.divergences:
                        return
                continue
            s = item.sample
            if self.speed > 0:
                if t_rec is None:
                    t_rec, t_wall = s.log_time_ns, time.monotonic()
                delay = (s.log_time_ns - t_rec) / 1e9 / self.speed - (time.monotonic() - t_wall)
                if delay > 0:
                    time.sleep(delay)
            pub = self._publisher(s.key, s.encoding)
            with self.lock:
                pub.put(s.payload)
                self.published += 1
                if item.step >= 0:
                    self.script.published(item.step)
                    self.counters.step = max(self.counters.step, item.step)
            if self.lockstep and item.step >= 0:
                self._await_taken(item.step, lambda: pub.put(s.payload))
        if self.script.serve:
            # the recording is out: keep standing in until the drivers waited for are done
            drivers = {s for s in self.wait_for if s in ("arbiter", "explorer")} or set(self.wait_for)
            while not self.stopped.is_set() and not drivers <= self.gone:
                time.sleep(0.2)

    def summary(self) -> dict:
        return {"run_id": self.keys.run_id, "published": self.published, "acts_served": self.acts,
                "plans_served": self.plans, "divergences": list(self.script.divergences)}


def _step_of(payload: bytes) -> int:
    try:
        return decode(payload, View).step
    except MessageError:
        return -1


def _refusal(key: str, error: str):
    if key.endswith("advisors/learned"):
        return ModelReply(ok=False, error=error)
    if key.endswith("advisors/legs"):
        return LegsReply(ok=False, error=error)
    if key.endswith(("/plan", "/learned")):
        return PlanReply(ok=False, error=error)
    if key.endswith("/advise"):
        return AdviseReply(ok=False, error=error)
    return SimReply(ok=False, error=error)
