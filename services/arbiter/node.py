"""The arbiter node: the controller of a task over Zenoh.

It follows `sim/view` from the first view on (the exploration path comes from there, and,
with `navigation.sensed_route` on, a sensed map of its own; the advisors own the sensed map and
answer whether the seen walls enclose a target) and `explorer/skeleton` until the final
version, then runs the `Navigator` over
the targets: plans from `planner/plan` (the skeleton learned during travel goes to
`planner/learned` first), advice from `advisors/advise` for each step (each new version of the
spatial model learned in travel goes to `advisors/learned` first, and is published on
`arbiter/model`), actions to `sim/act`. Every decision is published on `arbiter/decision` and
the run's JSON on `arbiter/result`.

A missing advisors service does not stall the robot: an advise request that gets no answer
within `bus.request_timeout_s` makes the decision a pause (logged and counted in the JSON as
`decisions_without_advice`), and each pause costs one of the target's actions. A missing
planner means no plan; the advisors still steer toward the target. SemaFORR-A (`ablation`)
resets the simulator itself, since no explorer runs.
"""

from __future__ import annotations

import json
import logging
import queue
import threading
import time

import zenoh

from services.advisors.panel import sensed_map
from services.planner.core import Plan
from services.simulator.client import SimClient
from shared import bus
from shared.config import Config, decision_digest
from shared.journal import Journal
from shared.logging import COVERAGE, Recording
from shared.node import Node
from shared.messages import (AdviseReply, AdviseRequest, DecisionRecord, LegsReply, LegsRequest, MessageError,
                             ModelReply, PlanReply,
                             PlanRequest, Point, SkeletonRequest, SkeletonUpdate, SpatialModelUpdate, View, decode,
                             encode, legs_bytes)
from shared.spatial import SpatialModel

from .journal import read_journal, take_up
from .following import Followed
from .run import coverage_of, learned_to, travel, travel_log
from .tasks import Navigator, plans_by_sensed_map

log = logging.getLogger("semaforr.arbiter")


class Patience:
    """Waiting for a lost service, once: after a wait that timed out, the arbiter goes on without
    the service (no more waits) until its liveliness token comes back."""

    def __init__(self, presence: bus.Presence, rejoin_s: float):
        self.presence, self.rejoin_s = presence, rejoin_s
        self.gave_up: dict[str, int] = {}

    def up(self, service: str) -> bool:
        """True when the service is up, or came back within `rejoin_s`."""
        p = self.presence
        if p.is_alive(service):
            return True
        if self.gave_up.get(service) == p.generation(service):
            return False
        if p.wait(service, self.rejoin_s):
            return True
        log.error("%s did not come back within %g s: going on without it", service, self.rejoin_s)
        self.gave_up[service] = p.generation(service)
        return False

    def ask(self, service: str, call):
        """`call()` once the service is up; asked again once if the service was lost during it (the
        news may come after the empty reply). (the answer, or None and why there is none)."""
        for attempt in (0, 1):
            if not self.up(service):
                return None, f"the {service} are gone (liveliness lost)" if service == "advisors" else \
                    f"the {service} is gone (liveliness lost)"
            try:
                return call(), ""
            except (bus.RequestTimeout, RuntimeError, MessageError) as exc:
                if attempt == 0 and self.presence.wait_lost(service, 2.0):
                    continue
                return None, str(exc)
        return None, "unreachable"  # pragma: no cover


class RemotePlanner:
    """The planner service behind the interface the Navigator expects of a planner. A planner
    that restarted (a new liveliness generation) is sent the newest skeleton again before the
    next plan; a lost planner is waited for (`Patience`) before a plan is given up."""

    def __init__(self, session: zenoh.Session, keys: bus.Keys, timeout_s: float, patience: Patience | None = None):
        self.session, self.keys, self.timeout_s = session, keys, timeout_s
        self.patience = patience
        self.sent_version = -1
        self.sent_generation = -1
        self.latest: SkeletonUpdate | None = None

    def _generation(self) -> int:
        return self.patience.presence.generation("planner") if self.patience is not None else 0

    def update(self, msg: SkeletonUpdate) -> None:
        self.latest = msg
        gen = self._generation()
        if msg.version <= self.sent_version and gen == self.sent_generation:
            return
        try:
            reply = decode(bus.request(self.session, self.keys.planner_learned, encode(msg), self.timeout_s), PlanReply)
            if reply.ok:
                self.sent_version, self.sent_generation = msg.version, gen
        except (bus.RequestTimeout, RuntimeError, MessageError) as exc:
            log.warning("the planner did not take skeleton version %d: %s", msg.version, exc)

    def plan(self, start: tuple[float, float], target: tuple[float, float],
             start_legs: dict[int, float] | None = None, end_legs: dict[int, float] | None = None) -> Plan | None:
        req = PlanRequest(self.keys.run_id, Point(*start), Point(*target), legs_bytes(start_legs),
                          legs_bytes(end_legs))

        def ask() -> PlanReply:
            if self.latest is not None and self._generation() != self.sent_generation:
                self.update(self.latest)  # a restarted planner: what it plans on first
            return decode(bus.request(self.session, self.keys.planner_plan, encode(req), self.timeout_s), PlanReply)

        if self.patience is None:
            try:
                reply, why = ask(), ""
            except (bus.RequestTimeout, RuntimeError, MessageError) as exc:
                reply, why = None, str(exc)
        else:
            reply, why = self.patience.ask("planner", ask)
        if reply is None:
            log.warning("no plan (%s): the advisors steer without one", why)
            return None
        if not reply.ok:
            return None
        return Plan([(w.x, w.y) for w in reply.waypoints], list(reply.regions), reply.start_rule, reply.target_rule,
                    reply.cost_m, reply.skeleton_version)


class RemoteModel:
    """The advisors' copy of the spatial model learned in travel. The Navigator hands each new
    version here (`hand`); it goes to `advisors/learned` before the next advice request
    (`ensure`, from inside that request's call), lock-step: the advisors answer a request only
    after they hold the version it was made under, as the panel does in one process. Advisors
    that restarted (a new liveliness generation) are handed it again."""

    def __init__(self, session: zenoh.Session, keys: bus.Keys, timeout_s: float, presence: bus.Presence | None = None):
        self.session, self.keys, self.timeout_s, self.presence = session, keys, timeout_s, presence
        self.latest: SpatialModelUpdate | None = None
        self.payload = b""  # `latest` encoded: the bytes for advisors/learned and arbiter/model alike
        self.sent_version = -1
        self.sent_generation = -1

    def _generation(self) -> int:
        return self.presence.generation("advisors") if self.presence is not None else 0

    def hand(self, model: SpatialModel) -> bytes:
        """Take a new version; its message encoded (once, for every key that carries it)."""
        self.latest = model.to_message(self.keys.run_id)
        self.payload = encode(self.latest)
        return self.payload

    def ensure(self) -> None:
        """Send the newest version unless the advisors of this generation hold it; an advisors
        service that does not take it raises (the advice request fails the same way)."""
        gen = self._generation()
        if self.latest is None or (self.latest.version <= self.sent_version and gen == self.sent_generation):
            return
        reply = decode(bus.request(self.session, self.keys.advisors_learned, self.payload, self.timeout_s),
                       ModelReply)
        if not reply.ok:
            raise RuntimeError(f"the advisors did not take spatial model version {self.latest.version}: "
                               f"{reply.error}")
        self.sent_version, self.sent_generation = self.latest.version, gen


class ArbiterNode(Node):
    service = "arbiter"

    def __init__(self, config: Config, run_id: str, world, targets: list[tuple[float, float]], seed: int = 0,
                 ablation: bool = False, recording: Recording | None = None, progress=None,
                 journal: str = "", resume: bool = False):
        """`world` is used only to score the run (coverage against the true free space), never to decide.
        `journal`: where the task's position is written as it goes; with `resume`, a journal of
        this run that has travel begun is taken up where it stopped (a restarted arbiter)."""
        super().__init__(config, run_id)
        self.journal_path, self.resume = journal, resume
        self.world, self.targets = world, targets
        self.seed, self.ablation = seed, ablation
        self.rec = recording or Recording(run_id)
        self.progress = progress
        self.views: queue.Queue = queue.Queue()
        self.final: SkeletonUpdate | None = None
        self.got_final = threading.Event()
        self.presence: bus.Presence | None = None
        self.patience: Patience | None = None
        self.nav: Navigator | None = None  # the travel's navigator, once `run` has begun it
        self.explored_positions = 0

    def start(self) -> "ArbiterNode":
        self.open()
        k = self.keys
        # the views are followed from the first one on, and no longer once exploration is over
        self._views = self.session.declare_subscriber(k.sim_view, lambda sample: self.views.put(sample.payload.to_bytes()))
        self.subscriber(k.explorer_skeleton, self._on_skeleton)
        self.hold_token()
        self.presence = bus.Presence(self.session, k.run_id, ["sim", "explorer", "planner", "advisors"],
                                     step=lambda: self.counters.step)
        self.patience = Patience(self.presence, self.cfg.bus.rejoin_timeout_s)
        self._decisions = self.publisher(k.arbiter_decision)
        self._model = self.publisher(k.arbiter_model)
        self.remote_model = RemoteModel(self.session, k, self.cfg.bus.request_timeout_s, self.presence)
        return self

    def _stop_following(self) -> None:
        if self._views is not None:
            self._views.undeclare()
            self._views = None

    def close(self) -> None:
        self._stop_following()
        if self.presence is not None:
            self.presence.undeclare()
            self.presence = None
        super().close()

    def _on_skeleton(self, sample: zenoh.Sample) -> None:
        msg = self.take(sample.payload.to_bytes(), SkeletonUpdate, "skeleton update")
        if msg is not None and self.rec.enabled and self.world is not None:
            # the coverage series through exploration (a score for the recording; nothing decides on it)
            self.rec.set_time(msg.step, msg.sim_time_s)  # this callback's thread has its own time
            self.rec.metric(COVERAGE, coverage_of(self.world, msg))
        if msg is not None and msg.final:
            self.final = msg
            self.got_final.set()
            self.views.put(None)  # wakes `_follow_exploration`, which may be waiting for a view
            if self.presence is not None:
                self.presence.retire("explorer")

    def _advise(self, req: AdviseRequest, view: View) -> AdviseReply | None:
        """The advisors' reply. Lost advisors are waited for (the robot stays put meanwhile, so a
        restart changes nothing but time); advisors that do not come back cost a pause each."""
        def ask() -> AdviseReply:
            self.remote_model.ensure()  # the model the request was made under comes first
            return decode(bus.request(self.session, self.keys.advisors_advise, encode(req),
                                      self.cfg.bus.request_timeout_s), AdviseReply)

        reply, why = self.patience.ask("advisors", ask)
        if reply is None:
            log.warning("step %d: no advice (%s); deciding without it", req.step, why)
            return AdviseReply(ok=False, step=req.step, error=why)
        return reply

    def _legs(self, req: LegsRequest) -> tuple[dict[int, float], dict[int, float]] | None:
        """A plan's legs from the advisors, who keep the sensed map; None (the planner's endpoint
        rules) when they cannot say."""
        def ask() -> LegsReply:
            return decode(bus.request(self.session, self.keys.advisors_legs, encode(req),
                                      self.cfg.bus.request_timeout_s), LegsReply)

        reply, why = self.patience.ask("advisors", ask)
        if reply is None or not reply.ok:
            log.warning("step %d: no legs for the plan (%s); its ends by the endpoint rules", req.step,
                        why or reply.error)
            return None
        return reply.legs()

    def _snapshot(self) -> SkeletonUpdate | None:
        """The skeleton a restarted arbiter takes up: the planner's (explored and learned), else
        the explorer's newest."""
        req = encode(SkeletonRequest(self.keys.run_id))
        for key in (self.keys.planner_snapshot, self.keys.explorer_snapshot):
            try:
                return decode(bus.request(self.session, key, req, self.cfg.bus.request_timeout_s), SkeletonUpdate)
            except (bus.RequestTimeout, RuntimeError, MessageError) as exc:
                log.warning("no skeleton from %s: %s", key, exc)
        if self.ablation:
            return None
        raise RuntimeError("resuming: neither the planner nor the explorer has a skeleton to give")

    def _next_view(self, timeout_s: float) -> View | None:
        try:
            payload = self.views.get(timeout=timeout_s)
        except queue.Empty:
            return None
        return self.take(payload, View, "view") if payload is not None else None

    def _follow_exploration(self, followed: Followed, timeout_s: float) -> None:
        """Every view the explorer's actions produce, up to the final skeleton's step."""
        cfg = self.cfg
        deadline = time.monotonic() + timeout_s
        while True:
            if self.got_final.is_set() and followed.last is not None and followed.last.step >= self.final.step:
                return
            if time.monotonic() > deadline:
                raise RuntimeError(f"no final skeleton within {timeout_s:g} s")
            for who in ("explorer", "sim"):
                if self.presence.lost_for(who) > cfg.bus.rejoin_timeout_s:
                    raise bus.ServiceGone(f"the {'simulator' if who == 'sim' else who} is gone before "
                                          f"exploration ended (liveliness lost) and did not come back "
                                          f"within {cfg.bus.rejoin_timeout_s:g} s")
            view = self._next_view(0.5)
            if view is not None and followed.observe(view):
                self.counters.step = view.step

    def run(self, wait_s: float = 60.0, explore_timeout_s: float = 3600.0) -> dict:
        """The task, from exploration's end (or the journal's position) to the run's JSON, which is
        published on `arbiter/result` and returned."""
        t_wall = time.perf_counter()
        cfg, k = self.cfg, self.keys
        sim = SimClient(self.session, k.run_id, cfg.bus.request_timeout_s, cfg.bus.rejoin_timeout_s)
        sim.wait_ready(wait_s)
        for name in ("planner", "advisors"):
            if not bus.wait_for_liveliness(self.session, k.alive(name), wait_s):
                raise RuntimeError(f"no {name} alive on {k.alive(name)} after {wait_s:g} s")
        bounds = sim.info().bounds
        # the advisors keep the sensed map (FindAWay, the enclosure question every ENCLOSED_EVERY
        # actions, and a plan's legs, asked on `advisors/legs`); the arbiter keeps one of its own
        # only for the sensed-map shortcut (navigation.sensed_route, off by default)
        followed = Followed(sensed_map(cfg, bounds) if plans_by_sensed_map(cfg) and cfg.navigation.sensed_route
                            else None)
        where = None
        if self.journal_path and self.resume:
            where = read_journal(self.journal_path, k.run_id, sim.status()[1], decision_digest(cfg))
            if where is not None and where.ended:
                where = None  # that run is over: this is a new one
        history = sim.history() if where is not None else []
        if where is not None:
            self._stop_following()
            followed.rebuild(history)
            explore = tuple(where.begin["explore"])
            log.info("resuming from the journal: %d targets done, at step %d, %d views rebuilt",
                     len(where.done), followed.last.step, len(history))
        elif self.ablation:
            self._stop_following()
            followed.observe(sim.reset(seed=self.seed))
            explore = (0.0, 0.0)
        else:
            # restarted mid-exploration with --resume: the episode's views so far come first
            followed.rebuild(sim.history() if self.resume else [])
            self._follow_exploration(followed, explore_timeout_s)
            log.info("exploration followed to step %d: %.3f s after the run began", followed.last.step,
                     time.perf_counter() - t_wall)
            explore = followed.explored()
            self._stop_following()  # from here on the views come back from sim/act
        skeleton = self.final if not self.ablation else None
        if where is not None:
            skeleton = self._snapshot()
        nav = Navigator(cfg, self._advise, RemotePlanner(self.session, k, cfg.bus.request_timeout_s, self.patience),
                        seed=self.seed, skeleton=skeleton, path=followed.path, sensed=followed.sensed,
                        run_id=k.run_id, bounds=bounds, legs=self._legs,
                        on_model=learned_to(self._take_model, self.rec.spatial_model))
        # for the run's picture (services.arbiter.figure): the positions before travel are the
        # exploration's, unless the task was taken up from a journal (then they hold travel too)
        self.nav, self.explored_positions = nav, (len(followed.path) if where is None else 0)
        result = self._travel(sim, nav, followed.last, where, history, explore, t_wall)
        self.session.put(k.arbiter_result, json.dumps(result).encode())
        bus.flush(self.session, k.sim_stats)  # the result is out before the session closes
        return result

    def _take_model(self, model: SpatialModel) -> None:
        """A new version of the model learned in travel: for the advisors (before the next advice)
        and on `arbiter/model`, one message encoded once."""
        self._model.put(self.remote_model.hand(model))

    def _travel(self, sim: SimClient, nav: Navigator, last: View, where, history, explore, t_wall: float) -> dict:
        """Travel to the targets from `last`, journaling where the task is and publishing every decision."""
        cfg, k = self.cfg, self.keys
        journal = Journal(self.journal_path) if self.journal_path else None
        note = (lambda kind, **fields: journal.write(kind, **fields)) if journal is not None else None
        resumed = {}
        start_index, resume_current, initial = 0, False, None
        if where is not None:
            start_index, resume_current, initial, resumed = take_up(nav, where, history, self.targets)
        elif note is not None:
            note("begin", run_id=k.run_id, episode=sim.status()[1], config=decision_digest(cfg), seed=self.seed,
                 ablation=self.ablation, targets=[list(t) for t in self.targets], explore=list(explore))
        show = travel_log(self.rec, nav, cfg, robot=False, world=self.world)  # the simulator's shows the robot

        def on_decision(index: int, view: View, d) -> None:
            self.counters.step = view.step
            self._decisions.put(encode(DecisionRecord(k.run_id, view.step, index, d.action, d.tier, d.advisor,
                                                      d.reason)))
            if note is not None:  # with the random state after it: a resumed task ties as this one would
                note("decision", step=view.step, index=index, tier=d.tier, advisor=d.advisor, action=str(d.action),
                     credits=list(nav.last_credits), rng=json.dumps(nav.arbiter.rng.bit_generator.state))
            show(index, view, d)

        try:
            result = travel(self.world, cfg, nav, last, self.targets, lambda v, a: sim.act(v.step, a), explore,
                            t_wall, self.seed, self.ablation, self.progress, on_decision, journal=note,
                            start_index=start_index, resume_current=resume_current, initial=initial)
            if note is not None:
                note("end")
        finally:
            if journal is not None:
                journal.close()
        if resumed:
            result["resumed"] = resumed
        result["run_id"], result["transport"] = k.run_id, "zenoh"
        result["faults"] = self.presence.report()
        result["bus"] = {"dropped": self.counters.dropped, "refused": self.counters.refused,
                         "last_error": self.counters.last_error}
        return result
