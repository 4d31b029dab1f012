"""The advisors node: follows `sim/view`, answers `advisors/advise` for the view of each step,
and takes each version of the spatial model learned in travel on `advisors/learned` (the
arbiter hands it over before the next request, lock-step).

A thin Zenoh adapter around `Panel`. Every view is observed in step order (the sensed map is
built from all of them, exploration included, so the node should be up before the robot
moves). A request for step N is answered once the view of step N has arrived; if it does not
come within `bus.request_timeout_s` the reply says so (`ok = False`) and the arbiter decides
without advice. Views are observed and requests answered in Zenoh's callbacks, one at a time
under the node's lock (no hand-off to another thread on a decision's path): views in step
order, each request on the views up to its step, so the answers do not depend on timing.
Malformed views and requests are logged, counted and dropped.
"""

from __future__ import annotations

import dataclasses
import logging
import threading

from shared import bus
from shared.node import Node, Refused
from shared.config import Config, decision_digest
from shared.journal import Journal, records
from shared.messages import (AdviseReply, AdviseRequest, LegsReply, LegsRequest, MessageError, ModelReply,
                             SpatialModelUpdate, View, decode, encode, legs_bytes)
from shared.spatial import SpatialModel

from .panel import Panel
from .sensed import plan_legs

log = logging.getLogger("semaforr.advisors")

KEEP_VIEWS = 256  # views kept for requests that come late


class AdvisorsNode(Node):
    service = "advisors"

    def __init__(self, config: Config, run_id: str, bounds: tuple[float, float, float, float] | None = None,
                 journal: str = "", resume: bool = False):
        """`journal`: every request answered is written there first; with `resume`, a restart
        replays that journal over the simulator's views, so the advisors' own memory (FindAWay's
        field, Unwedge's marks, ...) is what it was, not just the sensed map."""
        super().__init__(config, run_id)
        self.journal_path, self.resume = journal, resume
        self._config = decision_digest(config)
        self.journal: Journal | None = None
        self._last_regions: bytes | None = None
        self.pending: tuple[AdviseRequest, View] | None = None  # journaled, maybe never answered
        self.bounds = bounds
        self.panel: Panel | None = None
        self.arrived = threading.Condition(self.lock)  # a view was observed
        self._early: list[bytes] | None = []  # views that came while start() rebuilt the state
        self.views: dict[int, View] = {}
        self.last_step = -1
        self.recovered = 0  # views taken from the simulator's history at start

    def start(self, wait_s: float = 30.0) -> "AdvisorsNode":
        s = self.open()
        k = self.keys
        sim = None
        if self.bounds is None:  # the footprint comes from the simulator (never the walls)
            from services.simulator.client import SimClient

            sim = SimClient(s, k.run_id, self.cfg.bus.request_timeout_s, self.cfg.bus.rejoin_timeout_s)
            sim.wait_ready(wait_s)
            self.bounds = sim.info().bounds
        self.panel = Panel(self.cfg, self.bounds)
        self.subscriber(k.sim_view, self._on_view)
        if sim is not None:
            # joined mid-episode (a restart): the sensed map is rebuilt from every view so far, and
            # with a journal the requests answered before are answered again, in the same order
            history = sim.history()
            asked, models = self._journaled(sim.status()[1]) if self.resume and history else ({}, {})
            self._rebuild(history, asked, models)
        self.sim = sim
        self._episode_noted = False
        if self.journal_path:
            self.journal = Journal(self.journal_path)
        with self.lock:  # the views that came meanwhile, after the history's
            early, self._early = self._early, None
            for payload in early:
                self._take_view(payload)
        self._advice = self.publisher(k.advisors_advice)
        self.serves(k.advisors_advise, AdviseRequest, self._advise, lambda why: AdviseReply(ok=False, error=why))
        self.serves(k.advisors_learned, SpatialModelUpdate, self._learned, lambda why: ModelReply(ok=False, error=why))
        self.serves(k.advisors_legs, LegsRequest, self._legs, lambda why: LegsReply(ok=False, error=why))
        self.hold_token()
        if sim is not None:
            self.watch_simulator()
        return self

    def _rebuild(self, history: list[View], asked: dict, models: dict) -> None:
        with self.lock:
            for view in history:
                self._observe(view)
                req = asked.get(view.step)
                if req is not None:
                    if view.step in models:  # the model that request was answered under
                        self.panel.learned(SpatialModel.from_message(models[view.step]))
                    if view is history[-1]:
                        self.pending = (req, view)  # answered? the arbiter acted on it only if a view followed
                    else:
                        self.panel.advise(req, view)
            if None in models:  # taken after the last request answered
                self.panel.learned(SpatialModel.from_message(models[None]))
            self.recovered = len(history)
            if history:
                log.info("advisors: rebuilt from %d views (steps %d..%d) and %d journaled requests", len(history),
                         history[0].step, history[-1].step, len(asked))

    # -- views and requests, under the lock ---------------------------------------------------------

    def _on_view(self, sample) -> None:
        payload = sample.payload.to_bytes()
        with self.lock:
            if self._early is not None:
                self._early.append(payload)
                return
            try:
                self._take_view(payload)
            except Exception:  # never let one bad input kill the service
                log.exception("advisors: failed on a view")
                self.counters.count("dropped", "internal error on a view")

    def _take_view(self, payload: bytes) -> None:
        t0 = bus.stamp()
        view = self.take(payload, View, "view")
        if view is not None:
            self._observe(view)
            self.arrived.notify_all()
            bus.trace("view", view.step, t0, bus.stamp())

    def _journaled(self, episode: str) -> tuple[dict[int, AdviseRequest], dict]:
        """The requests answered before in this run and simulator episode, by step (the journal),
        and the spatial models taken, by the step of the first request answered under each (None:
        one taken after the last request)."""
        asked: dict[int, AdviseRequest] = {}
        models: dict = {}
        model = None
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
                if model is not None:
                    models[req.step], model = model, None
            elif rec.get("t") == "model" and mine:
                try:
                    model = decode(rec["m"], SpatialModelUpdate)
                except (MessageError, KeyError) as exc:
                    log.warning("journal %s: a spatial model that does not decode (%s): skipped", self.journal_path,
                                exc)
        if model is not None:
            models[None] = model
        return asked, models

    def _note_episode(self) -> None:
        if not self._episode_noted and self.sim is not None:
            self.journal.write("episode", run_id=self.keys.run_id, id=self.sim.status()[1], config=self._config)
            self._episode_noted = True
            self._last_regions = None

    def _note(self, req: AdviseRequest) -> None:
        if self.journal is None:
            return
        self._note_episode()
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

    def _view_of(self, step: int, refusal) -> View:
        """The view of `step`, once it has come (called under the lock, which waiting lets go of,
        so views keep coming in); refused with `refusal(why)` if it does not come in time."""
        self.arrived.wait_for(lambda: step in self.views, self.cfg.bus.request_timeout_s)
        view = self.views.get(step)
        if view is None:
            why = f"no view of step {step} arrived"
            raise Refused(why, refusal(why))
        return view

    def _advise(self, req: AdviseRequest) -> bytes:
        """The panel's answer for the view of the request's step, once that view has come. The
        answer is encoded once, for the reply and for `advisors/advice`."""
        view = self._view_of(req.step, lambda why: AdviseReply(ok=False, step=req.step, error=why))
        if self.pending is not None and self.pending[0].step == req.step:
            self.pending = None  # asked again: answered once, now
        self._note(req)
        reply = encode(self.panel.advise(req, view))
        self._advice.put(reply)
        return reply

    def _legs(self, req: LegsRequest) -> LegsReply:
        """A plan's legs through the sensed map as it is at the view of the request's step (views
        up to that step, as the arbiter has them: it asks when a target begins, before it acts).
        Asking changes nothing the advisors keep, so it is not journaled."""
        self._view_of(req.step, lambda why: LegsReply(ok=False, step=req.step, error=why))
        if self.last_step > req.step:
            why = f"the sensed map has views past step {req.step} (up to {self.last_step})"
            raise Refused(why, LegsReply(ok=False, step=req.step, error=why))
        sensed = self.panel.sensed
        if sensed is None:  # advisors.sensed_map off: no legs, the planner takes its endpoint rules
            return LegsReply(ok=True, step=req.step)
        start, end = plan_legs(sensed, (req.start.x, req.start.y), (req.target.x, req.target.y), req.centre_array(),
                               req.start_within_m, req.target_within_m, req.margin_m)
        return LegsReply(ok=True, step=req.step, start_legs=legs_bytes(start), end_legs=legs_bytes(end))

    def _learned(self, msg: SpatialModelUpdate) -> ModelReply:
        """A version of the spatial model learned in travel: journaled, then what every later
        request is answered under."""
        if self.journal is not None:
            self._note_episode()
            self.journal.write("model", m=encode(msg))
        self.panel.learned(SpatialModel.from_message(msg))
        return ModelReply(ok=True, version=msg.version)

    def close(self) -> None:
        super().close()
        if self.journal is not None:
            self.journal.close()
