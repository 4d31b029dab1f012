"""The explorer node: HLC as the controller during exploration, a thin adapter over Zenoh.

It drives the simulator in lock-step (act -> view -> decide), publishes every new skeleton
version on `explorer/skeleton` (the last one `final`), answers `explorer/snapshot` with the
newest, holds `explorer/alive`, and logs the passage grid, candidates and skeleton to Rerun
through the same `ExplorerLog` hooks as the in-process wiring (`show.py`).
"""

from __future__ import annotations

import logging

from services.planner.node import snapshot_of
from services.simulator.client import SimClient, ViewFeed
from shared import bus
from shared.config import Config
from shared.logging import Recording
from shared.messages import SkeletonRequest, SkeletonUpdate, View, encode
from shared.node import Node

from .core import HLCExplorer
from .run import grid_digest, run_exploration

log = logging.getLogger("semaforr.explorer")


class ExplorerNode(Node):
    """HLC as the controller during exploration: drives the simulator over Zenoh (or, with
    `follow`, rebuilds the model from the views someone else's actions produce: a replay),
    publishes every skeleton version, answers `explorer/snapshot` with the newest, and holds
    `explorer/alive` while it explores and serves."""

    service = "explorer"

    def __init__(self, config: Config, run_id: str, recording: Recording | None = None, seed: int = 0,
                 follow: bool = False, resume: bool = False, wait_for: tuple[str, ...] = (), wait_s: float = 60.0):
        super().__init__(config, run_id)
        self.recording = recording
        self.seed, self.follow, self.resume = seed, follow, resume
        self.wait_for, self.wait_s = tuple(wait_for), wait_s
        self.latest = SkeletonUpdate(run_id, 0, 0, 0.0, [], [])
        self.sim = None
        self.history: list[View] = []

    def start(self, session=None) -> "ExplorerNode":
        s = self.open(session)
        k = self.keys
        if self.follow:  # rebuild the model from views others' actions produce (a replay, a live run)
            self.sim = ViewFeed(s, k.run_id, self.wait_s)
        else:
            self.sim = SimClient(s, k.run_id, self.cfg.bus.request_timeout_s, self.cfg.bus.rejoin_timeout_s)
            self.sim.wait_ready(self.wait_s)
        resuming = self.resume and not self.follow and self.sim.newest() >= 0
        waited = self.wait_for if not (self.follow or resuming) else ()
        for name in waited:
            key = k.alive(name)
            if not bus.wait_for_liveliness(s, key, self.wait_s):
                raise RuntimeError(f"explorer: nothing alive on {key} after {self.wait_s:g} s")
        if waited:  # and the simulator has their subscriptions before it puts the first view
            self.sim.wait_seen(waited, self.wait_s)
        self.history = self.sim.history() if resuming else []
        self._pub = self.publisher(k.explorer_skeleton)
        self.serves(k.explorer_snapshot, SkeletonRequest, lambda req: snapshot_of(req, k.run_id, self.latest), None)
        self.hold_token()
        return self

    def publish(self, msg: SkeletonUpdate) -> None:
        with self.lock:
            self.latest = msg
        self._pub.put(encode(msg))

    def explore(self):
        """Explore to the end (lock-step with the simulator); (explorer core, last view, wall s)."""
        return run_exploration(self.sim, self.cfg, self.keys.run_id, seed=self.seed, recording=self.recording,
                               publisher=self, history=self.history)

    def summary(self, core: HLCExplorer, last: View, wall_s: float) -> dict:
        out = {"run_id": self.keys.run_id, "decisions": len(core.points), "sim_time_s": round(last.sim_time_s, 3),
               "distance_m": round(core.distance_m, 3), "passages": len(core.passages),
               "grid_sha256": grid_digest(core.grid),
               "skeleton": {"vertices": len(core.skeleton.regions), "edges": len(core.skeleton.edges),
                            "version": core.skeleton.version}, "wall_time_s": round(wall_s, 3)}
        if self.history:
            out["resumed_from_step"] = self.history[-1].step
        if self.follow:
            out["followed"] = True
            out["divergences"] = len(self.sim.divergences)
            out["dropped"] = self.sim.dropped  # malformed samples on the followed keys
        return out

    def close(self) -> None:
        if isinstance(self.sim, ViewFeed):
            self.sim.close()
        super().close()
