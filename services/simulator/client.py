"""Two ways to drive the simulator with one interface: over Zenoh, or in-process.

`SimClient` sends lock-step requests to a simulator node; `LocalSim` calls the core directly.
Both offer `reset(start, seed) -> View` and `act(step, action) -> View` and raise `SimRefused`
when the simulator says no, so a driver never knows (or cares) which wiring it runs on.
"""

from __future__ import annotations

import zenoh

from shared import bus
from shared.messages import ActRequest, Action, Pose, ResetRequest, SimReply, View, WorldInfo, decode, encode

from .core import ActionRefused, Simulator


class SimRefused(RuntimeError):
    pass


class SimClient:
    def __init__(self, session: zenoh.Session, run_id: str, timeout_s: float = 10.0):
        self.session = session
        self.keys = bus.Keys(run_id)
        self.timeout_s = timeout_s

    def wait_ready(self, timeout_s: float = 20.0) -> None:
        if not bus.wait_for_liveliness(self.session, self.keys.sim_alive, timeout_s):
            raise bus.RequestTimeout(f"no simulator alive on {self.keys.sim_alive} after {timeout_s:g} s")

    def _call(self, key: str, msg) -> View:
        reply = decode(bus.request(self.session, key, encode(msg), self.timeout_s), SimReply)
        if not reply.ok or reply.view is None:
            raise SimRefused(reply.error or "simulator replied without a view")
        return reply.view

    def reset(self, start: Pose | None = None, seed: int = 0, world: str = "") -> View:
        return self._call(self.keys.sim_reset, ResetRequest(self.keys.run_id, world, start, seed))

    def info(self) -> WorldInfo:
        return decode(bus.request(self.session, self.keys.sim_info, b"", self.timeout_s), WorldInfo)

    def act(self, step: int, action: Action) -> View:
        return self._call(self.keys.sim_act, ActRequest(self.keys.run_id, step, action))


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
