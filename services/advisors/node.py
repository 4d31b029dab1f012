"""The advisors node: follows `sim/view`, answers `advisors/advise` for the view of each step.

A thin Zenoh adapter around `Panel`. Every view is observed in step order (the sensed map is
built from all of them, exploration included, so the node should be up before the robot
moves). A request for step N is answered once the view of step N has arrived; if it does not
come within `bus.request_timeout_s` the reply says so (`ok = False`) and the arbiter decides
without advice. One worker thread does all the work, in arrival order, so the answers do not
depend on timing. Malformed views and requests are logged, counted and dropped.
"""

from __future__ import annotations

import dataclasses
import logging
import queue
import threading
import time

import zenoh

from shared import bus
from shared.config import Config, decision_digest
from shared.journal import Journal, records
from shared.messages import AdviseReply, AdviseRequest, MessageError, View, decode, encode

from .panel import Panel

log = logging.getLogger("semaforr.advisors")

KEEP_VIEWS = 256  # views kept for requests that come late


class AdvisorsNode(bus.ServingNode):
    node_name = "advisors"

    def __init__(self, config: Config, run_id: str, bounds: tuple[float, float, float, float] | None = None,
                 journal: str = "", resume: bool = False):
        """`journal`: every request answered is written there first; with `resume`, a restart
        replays that journal over the simulator's views, so the advisors' own memory (FindAWay's
        field, Unwedge's marks, ...) is what it was, not just the sensed map."""
        super().__init__()
        self.journal_path, self.resume = journal, resume
        self._config = decision_digest(config)
        self.journal: Journal | None = None
        self._last_regions: bytes | None = None
        self.pending: tuple[AdviseRequest, View] | None = None  # journaled, maybe never answered
        self.cfg = config
        self.keys = bus.Keys(run_id)
        self.bounds = bounds
        self.panel: Panel | None = None
        self.inbox: queue.Queue = queue.Queue()
        self.views: dict[int, View] = {}
        self.last_step = -1
        self.recovered = 0  # views taken from the simulator's history at start

    def start(self, wait_s: float = 30.0) -> "AdvisorsNode":
        self.session = s = bus.open_session(self.cfg.bus)
        k = self.keys
        sim = None
        if self.bounds is None:  # the footprint comes from the simulator (never the walls)
            from services.simulator.client import SimClient

            sim = SimClient(s, k.run_id, self.cfg.bus.request_timeout_s, self.cfg.bus.rejoin_timeout_s)
            sim.wait_ready(wait_s)
            self.bounds = sim.info().bounds
        self.panel = Panel(self.cfg, self.bounds)
        self._sub = s.declare_subscriber(k.sim_view, lambda sample: self.inbox.put(("view", sample.payload.to_bytes())))
        if sim is not None:
            # joined mid-episode (a restart): the sensed map is rebuilt from every view so far, and
            # with a journal the requests answered before are answered again, in the same order
            history = sim.history()
            asked = self._journaled(sim.status()[1]) if self.resume and history else {}
            for view in history:
                self._observe(view)
                req = asked.get(view.step)
                if req is not None:
                    if view is history[-1]:
                        self.pending = (req, view)  # answered? the arbiter acted on it only if a view followed
                    else:
                        self.panel.advise(req, view)
            self.recovered = len(history)
            if history:
                log.info("advisors: rebuilt from %d views (steps %d..%d) and %d journaled requests", len(history),
                         history[0].step, history[-1].step, len(asked))
        self.sim = sim
        self._episode_noted = False
        if self.journal_path:
            self.journal = Journal(self.journal_path)
        self._advice = s.declare_publisher(k.advisors_advice, encoding=bus.MSGPACK,
                                           congestion_control=zenoh.CongestionControl.BLOCK)
        self._queryables = [s.declare_queryable(k.advisors_advise, lambda q: self.inbox.put(("query", q))),
                            s.declare_queryable(k.advisors_stats, self._on_stats)]
        self._token = s.liveliness().declare_token(k.advisors_alive)
        self._worker = threading.Thread(target=self._work, name="advisors", daemon=True)
        self._worker.start()
        if sim is not None:
            self.watch_simulator(k.run_id, self.cfg.bus.rejoin_timeout_s)
        return self

    # -- the worker: views and requests in arrival order -----------------------------------------

    def _take_view(self, payload: bytes) -> None:
        try:
            view = decode(payload, View)
        except MessageError as exc:
            with self.lock:
                self.counters.count("dropped", str(exc))
            log.warning("dropped a malformed view: %s", exc)
            return
        self._observe(view)

    def _journaled(self, episode: str) -> dict[int, AdviseRequest]:
        """The requests answered before in this run and simulator episode, by step (the journal)."""
        asked: dict[int, AdviseRequest] = {}
        regions = b""
        mine = False
        for rec in records(self.journal_path) if self.journal_path else ():
            if not isinstance(rec, dict):
                continue
            if rec.get("t") == "episode":
                mine = rec.get("run_id") == self.keys.run_id and rec.get("id") == episode
                if mine and rec.get("config", self._config) != self._config:
                    log.error("journal %s was written under config %s, these advisors run %s: not replaying it "
                              "(the sensed map is rebuilt from the views alone)", self.journal_path,
                              rec.get("config"), self._config)
                    mine = False
            elif rec.get("t") == "req" and mine:
                try:
                    req = decode(rec["m"], AdviseRequest)
                except (MessageError, KeyError) as exc:
                    log.warning("journal %s: a request that does not decode (%s): skipped", self.journal_path, exc)
                    continue
                if rec.get("same_regions"):
                    req = dataclasses.replace(req, regions=regions)
                regions = req.regions
                asked[req.step] = req
        return asked

    def _note(self, req: AdviseRequest) -> None:
        if self.journal is None:
            return
        if not self._episode_noted and self.sim is not None:
            self.journal.write("episode", run_id=self.keys.run_id, id=self.sim.status()[1], config=self._config)
            self._episode_noted = True
            self._last_regions = None
        same = req.regions == self._last_regions
        self._last_regions = req.regions
        self.journal.write("req", m=encode(dataclasses.replace(req, regions=b"") if same else req), same_regions=same)

    def _observe(self, view: View) -> None:
        if view.step <= self.last_step and (view.step in self.views or view.step > 0):
            return  # a repeat (or a view the history already gave)
        if self.pending is not None and view.step > self.pending[0].step:
            self.panel.advise(*self.pending)  # it was answered: the robot moved on
            self.pending = None
        self.panel.observe(view)
        self.views[view.step] = view
        self.last_step = max(self.last_step, view.step)
        with self.lock:
            self.counters.step = self.last_step
        for old in [s for s in self.views if s < self.last_step - KEEP_VIEWS]:
            del self.views[old]

    def _answer(self, query: zenoh.Query) -> None:
        with self.lock:
            self.counters.count("received")
        try:
            req = decode(query.payload.to_bytes() if query.payload is not None else b"", AdviseRequest)
        except MessageError as exc:
            with self.lock:
                self.counters.count("dropped", str(exc))
            log.warning("dropped a malformed advise request: %s", exc)
            with query:
                bus.reply(query, AdviseReply(ok=False, error=f"malformed request: {exc}"))
            return
        deadline = time.monotonic() + self.cfg.bus.request_timeout_s
        while req.step not in self.views and time.monotonic() < deadline:
            try:
                kind, item = self.inbox.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                break
            if kind == "view":
                self._take_view(item)
            else:
                self.inbox.put((kind, item))  # another request: after this one
                time.sleep(0.001)
        view = self.views.get(req.step)
        with query:
            if view is None:
                with self.lock:
                    self.counters.count("refused", f"no view of step {req.step}")
                bus.reply(query, AdviseReply(ok=False, step=req.step, error=f"no view of step {req.step} arrived"))
                return
            if self.pending is not None and self.pending[0].step == req.step:
                self.pending = None  # asked again: answered once, now
            self._note(req)
            reply = self.panel.advise(req, view)
            with self.lock:
                self.counters.count("served")
            bus.reply(query, reply)
        self._advice.put(encode(reply))

    def _work(self) -> None:
        while not self.stopped.is_set():
            try:
                kind, item = self.inbox.get(timeout=0.2)
            except queue.Empty:
                continue
            try:
                if kind == "view":
                    self._take_view(item)
                else:
                    self._answer(item)
            except Exception:  # never let one bad input kill the service
                log.exception("advisors: failed on a %s", kind)
                with self.lock:
                    self.counters.count("dropped", f"internal error on a {kind}")

    def entities(self) -> list:
        return [self._token, self._queryables, self._sub, self._advice]

    def close(self) -> None:
        super().close()
        if self.journal is not None:
            self.journal.close()
