"""The simulator node: a thin Zenoh adapter around `Simulator`, with Rerun logging.

It serves `sim/reset` and `sim/act` as queryables (lock-step: one act -> one new view with the
next step number), publishes every view on `sim/view`, serves its counters on `sim/stats` and
holds a liveliness token on `sim/alive`. A payload that does not decode is logged, counted and
answered with a refusal; the node keeps serving.
"""

from __future__ import annotations

import logging
import uuid

import numpy as np

from shared.config import Config
from shared.logging import Recording
from shared.messages import ActRequest, History, HistoryRequest, ResetRequest, SimReply, View, WorldInfo, encode
from shared.node import Node
from worlds import WorldError, load_world

from .core import ActionRefused, Simulator

log = logging.getLogger("semaforr.simulator")

HISTORY_PAGE = 500  # views per `sim/history` reply (~1.4 MB with 660 beams)


def history_of(episode: list, req: HistoryRequest, run_id: str, episode_id) -> History:
    """One `sim/history` reply: the episode's views from `req.first_step` to `req.last_step`
    (the newest when negative), at most `HISTORY_PAGE` of them (the simulator and the robot
    service answer alike)."""
    newest = episode[-1].step if episode else -1
    last = newest if req.last_step < 0 else min(req.last_step, newest)
    first = episode[0].step if episode else 0
    page = episode[max(0, req.first_step - first):max(0, last - first + 1)][:HISTORY_PAGE]
    return History(run_id, newest, page, episode=episode_id)


def world_info_of(world) -> WorldInfo:
    return WorldInfo(world.name, *map(float, world.bounds))


class SimulatorNode(Node):
    service = "simulator"

    def __init__(self, config: Config, world: str, run_id: str, recording: Recording | None = None):
        super().__init__(config, run_id)
        self.world_spec = world
        self.core = Simulator(load_world(world, config.robot.radius_m, config.sim.start), config)
        self.recording = recording or Recording(run_id)
        self.episode: list[View] = []  # every view since the last reset, for services that restart
        self.episode_id = ""
        self._log_world()

    def start(self) -> "SimulatorNode":
        self.open()
        k = self.keys
        self._pub = self.publisher(k.sim_view, express=True)  # lose no view
        self._world_pub = self.publisher(k.sim_world)
        refuse = lambda why: SimReply(ok=False, error=why)  # noqa: E731
        self.serves(k.sim_reset, ResetRequest, self._on_reset, refuse, (ActionRefused, WorldError))
        self.serves(k.sim_act, ActRequest, self._on_act, refuse, (ActionRefused, WorldError))
        self.serves(k.sim_info, None, lambda _: world_info_of(self.core.world), refuse)
        self.serves(k.sim_history, HistoryRequest, self._on_history,
                    lambda why: History(self.keys.run_id, -1, ok=False, error=why), (ActionRefused,))
        self.serves_seen()
        self.hold_token()
        log.info("simulator serving %s on %s (world %s, %d segments)", k.run_id,
                 self.cfg.bus.listen or self.cfg.bus.connect, self.core.world.name,
                 len(self.core.world.segments))
        return self

    def close(self) -> None:
        super().close()
        self.recording.close()

    def on_refused(self, exc: Exception) -> None:
        self.recording.event(f"refused: {exc}", level="WARN")

    # -- handlers -----------------------------------------------------------------------------

    def _on_reset(self, req: ResetRequest) -> SimReply:
        if req.run_id != self.keys.run_id:
            raise ActionRefused(f"run id {req.run_id!r} is not this node's {self.keys.run_id!r}")
        if req.world and req.world != self.world_spec:
            self.core = Simulator(load_world(req.world, self.cfg.robot.radius_m, self.cfg.sim.start), self.cfg)
            self.world_spec = req.world
            self._log_world()
        view = self.core.reset(req.run_id, req.start, req.seed)
        self.episode = []
        self.episode_id = uuid.uuid4().hex[:12]
        self._world_pub.put(encode(world_info_of(self.core.world)))
        self.recording.event(f"reset: world {self.core.world.name}, seed {req.seed}, start "
                             f"({view.pose.x:.2f}, {view.pose.y:.2f}, {view.pose.theta:.3f})")
        return self._publish(view)

    def _on_act(self, req: ActRequest) -> SimReply:
        if req.run_id != self.keys.run_id:
            raise ActionRefused(f"run id {req.run_id!r} is not this node's {self.keys.run_id!r}")
        return self._publish(self.core.act(req.step, req.action))

    def _on_history(self, req: HistoryRequest) -> History:
        if req.run_id != self.keys.run_id:
            raise ActionRefused(f"run id {req.run_id!r} is not this node's {self.keys.run_id!r}")
        return history_of(self.episode, req, self.keys.run_id, self.episode_id)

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
        if view.step % self.cfg.log.scan_every == 0:
            rec.scan(p.x, p.y, p.theta, view.ranges_array().astype(np.float64), view.angles(), view.range_max)
        if view.collided:
            rec.event(f"step {view.step}: {view.action} stopped at contact", level="WARN")
