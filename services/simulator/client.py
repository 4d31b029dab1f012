"""Two ways to drive the simulator with one interface: over Zenoh, or in-process.

`SimClient` sends lock-step requests to a simulator node; `LocalSim` calls the core directly.
Both offer `reset(start, seed) -> View` and `act(step, action) -> View` and raise `SimRefused`
when the simulator says no, so a driver never knows (or cares) which wiring it runs on.
"""

from __future__ import annotations

import zenoh

from shared import bus
import logging
import queue
import time

from shared.messages import (ActRequest, Action, History, HistoryRequest, MessageError, Pose, ResetRequest, Seen,
                             SimReply, View, WorldInfo, decode, encode)

from .core import ActionRefused, Simulator

log = logging.getLogger("semaforr.simulator.client")


class SimRefused(RuntimeError):
    pass


class SimClient:
    """Lock-step requests to a simulator node. A simulator that loses its liveliness is waited
    for up to `rejoin_s`; one that does not come back ends the run with `bus.ServiceGone`."""

    def __init__(self, session: zenoh.Session, run_id: str, timeout_s: float = 10.0, rejoin_s: float = 30.0):
        self.session = session
        self.keys = bus.Keys(run_id)
        self.timeout_s = timeout_s
        self.rejoin_s = rejoin_s
        self.presence = bus.Presence(session, run_id, ["sim"])

    def wait_ready(self, timeout_s: float = 20.0) -> None:
        if not self.presence.wait("sim", timeout_s):
            raise bus.RequestTimeout(f"no simulator alive on {self.keys.sim_alive} after {timeout_s:g} s")

    def wait_seen(self, services, timeout_s: float) -> None:
        """Until the simulator sees every one of `services`' tokens (`sim/seen`), so it sends
        them every view from the next one on: asked again every 5 ms."""
        deadline = time.monotonic() + timeout_s
        while True:
            missing = set(services) - set(decode(self._request(self.keys.sim_seen, b""), Seen).services)
            if not missing:
                return
            if time.monotonic() > deadline:
                raise bus.RequestTimeout(f"the simulator does not see {', '.join(sorted(missing))} after "
                                         f"{timeout_s:g} s")
            time.sleep(0.005)

    def _request(self, key: str, payload: bytes) -> bytes:
        for attempt in (0, 1):
            if not self.presence.is_alive("sim") and self.presence.generation("sim"):
                if not self.presence.wait("sim", self.rejoin_s):
                    faults = self.presence.report()
                    step = faults[-1]["lost_at_step"] if faults else -1
                    raise bus.ServiceGone(f"the simulator is gone (liveliness lost{f' after step {step}' if step >= 0 else ''})"
                                          f" and did not come back within {self.rejoin_s:g} s")
            try:
                return bus.request(self.session, key, payload, self.timeout_s)
            except bus.RequestTimeout:
                if attempt or not self.presence.wait_lost("sim", min(2.0, self.rejoin_s)):
                    raise  # alive but silent: not a fault this client can wait out
        raise AssertionError("unreachable")  # pragma: no cover

    def _call(self, key: str, msg) -> View:
        reply = decode(self._request(key, encode(msg)), SimReply)
        if not reply.ok or reply.view is None:
            raise SimRefused(reply.error or "simulator replied without a view")
        return reply.view

    def reset(self, start: Pose | None = None, seed: int = 0, world: str = "") -> View:
        return self._call(self.keys.sim_reset, ResetRequest(self.keys.run_id, world, start, seed))

    def info(self) -> WorldInfo:
        return decode(self._request(self.keys.sim_info, b""), WorldInfo)

    def act(self, step: int, action: Action) -> View:
        return self._call(self.keys.sim_act, ActRequest(self.keys.run_id, step, action))

    def status(self) -> tuple[int, str]:
        """The newest step of the simulator's episode (-1: not reset yet) and the episode's id."""
        req = HistoryRequest(self.keys.run_id, 2**62)
        page = decode(self._request(self.keys.sim_history, encode(req)), History)
        if not page.ok:
            raise SimRefused(page.error)
        return page.newest, page.episode

    def newest(self) -> int:
        return self.status()[0]

    def history(self, first_step: int = 0) -> list[View]:
        """Every view of the simulator's episode from `first_step` on, page by page: what a
        restarted service rebuilds its state from."""
        views: list[View] = []
        while True:
            req = HistoryRequest(self.keys.run_id, first_step + len(views))
            page = decode(self._request(self.keys.sim_history, encode(req)), History)
            if not page.ok:
                raise SimRefused(page.error)
            views += page.views
            if not page.views or views[-1].step >= page.newest:
                return views


class ViewFeed:
    """The third wiring: follow the views someone else's actions produce (a live run or a
    replayed recording) behind the same `reset` / `act` interface, so a controller rebuilds
    its model from them without driving. `act(step, action)` returns the view of step + 1 and
    counts a divergence when that view came from another action than the one decided."""

    def __init__(self, session: zenoh.Session, run_id: str, timeout_s: float = 60.0):
        self.keys = bus.Keys(run_id)
        self.timeout_s = timeout_s
        self.inbox: queue.Queue = queue.Queue()
        self.world: WorldInfo | None = None
        self.divergences: list[str] = []
        self.dropped = 0
        self.last_step = -1
        self._sub = session.declare_subscriber(f"{bus.PREFIX}/{run_id}/sim/*",
                                               lambda s: self.inbox.put((str(s.key_expr), s.payload.to_bytes())))

    def close(self) -> None:
        self._sub.undeclare()

    def _next(self, want: str):
        deadline = time.monotonic() + self.timeout_s
        while True:
            try:
                key, payload = self.inbox.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise bus.RequestTimeout(f"no {want} on {self.keys.sim_view} within {self.timeout_s:g} s") from None
            try:
                if key == self.keys.sim_world:
                    self.world = decode(payload, WorldInfo)
                    if want == "world":
                        return self.world
                elif key == self.keys.sim_view:
                    view = decode(payload, View)
                    if view.step > self.last_step or (view.step == 0 and self.last_step < 0):
                        self.last_step = view.step
                        if want == "view":
                            return view
            except MessageError as exc:
                self.dropped += 1
                log.warning("dropped a malformed sample on %s: %s", key, exc)

    def info(self) -> WorldInfo:
        return self.world if self.world is not None else self._next("world")

    def reset(self, start: Pose | None = None, seed: int = 0, world: str = "") -> View:
        return self._next("view")

    def act(self, step: int, action: Action) -> View:
        view = self._next("view")
        if view.step != step + 1 or view.action != action:
            self.divergences.append(f"step {step}: decided {action}, the followed run did {view.action} "
                                    f"(next view {view.step})")
        return view


class LocalSim:
    def __init__(self, core: Simulator, run_id: str):
        self.core = core
        self.run_id = run_id

    def info(self) -> WorldInfo:
        w = self.core.world
        return WorldInfo(w.name, *map(float, w.bounds))

    def reset(self, start: Pose | None = None, seed: int = 0, world: str = "") -> View:
        try:
            return self.core.reset(self.run_id, start, seed)
        except ActionRefused as exc:
            raise SimRefused(str(exc)) from None

    def act(self, step: int, action: Action) -> View:
        try:
            return self.core.act(step, action)
        except ActionRefused as exc:
            raise SimRefused(str(exc)) from None
