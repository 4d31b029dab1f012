"""The explorer node: HLC as the controller during exploration, a thin adapter over Zenoh.

It drives the simulator in lock-step (act -> view -> decide), publishes every new skeleton
version on `explorer/skeleton` (the last one `final`), answers `explorer/snapshot` with the
newest, holds `explorer/alive`, and logs the passage grid, candidates and skeleton to Rerun.
The same `ExplorerLog` hooks serve the in-process wiring, so both record the same thing.
"""

from __future__ import annotations

import logging
import threading

import numpy as np
import zenoh

from shared import bus
from shared.logging import CANDIDATE, CANDIDATES, EXPLORER_EVENTS, Recording
from shared.messages import Action, SkeletonUpdate, View, encode

from .core import HLCExplorer
from .figures import passage_colour

log = logging.getLogger("semaforr.explorer")


class ExplorerLog:
    """What the explorer shows in Rerun, at each decision (robot, scan) and as the model changes."""

    def __init__(self, recording: Recording, radius: float, grid_every: int = 10):
        self.rec = recording
        self.radius = radius
        self.grid_every = grid_every

    def after_decision(self, core: HLCExplorer, view: View, action: Action | None, new_skeleton: bool) -> None:
        rec = self.rec
        if not rec.enabled:
            return
        rec.set_time(view.step, view.sim_time_s)
        p = view.pose
        rec.robot(p.x, p.y, p.theta, self.radius)
        rec.scan(p.x, p.y, p.theta, view.ranges_array().astype(np.float64), view.angles(), view.range_max)
        for text in core.drain_events():
            rec.event(text, path=EXPLORER_EVENTS)
        if new_skeleton or view.step % self.grid_every == 0 or action is None:
            self.model(core)

    def model(self, core: HLCExplorer) -> None:
        g = core.grid
        cells = g.passage_cells()
        centres = g.centres(cells)
        colours = np.array([passage_colour(int(k)) for k in cells[:, 2]]).reshape(-1, 4)
        obs = g.obstructed_cells()
        obs_c = g.centres(obs)
        self.rec.passage_grid(centres, colours, obs_c, g.cell)
        current = core.passages.get(core.current_passage)
        self.rec.stretches(CANDIDATE, [(current.candidate.stretch.start, current.candidate.stretch.end)]
                           if current else [])
        self.rec.stretches(CANDIDATES, [(c.stretch.start, c.stretch.end) for c in core.candidates],
                           colour=(160, 160, 255))
        sk = core.skeleton
        edges = [[(sk.regions[e.a].x, sk.regions[e.a].y), e.endpoint_a, e.endpoint_b,
                  (sk.regions[e.b].x, sk.regions[e.b].y)] for e in sk.edges.values()]
        self.rec.skeleton(sk.centres(), edges)


class SkeletonPublisher:
    """Publishes skeleton versions and serves the newest snapshot; counts malformed requests."""

    def __init__(self, session: zenoh.Session, run_id: str):
        self.keys = bus.Keys(run_id)
        self.session = session
        self.lock = threading.Lock()
        self.latest: SkeletonUpdate = SkeletonUpdate(run_id, 0, 0, 0.0, [], [])
        self.counters = bus.Counters()
        self.pub = session.declare_publisher(self.keys.explorer_skeleton, encoding=bus.MSGPACK,
                                              congestion_control=zenoh.CongestionControl.BLOCK)
        self.queryables = [session.declare_queryable(self.keys.explorer_snapshot, self._on_snapshot),
                           session.declare_queryable(self.keys.explorer_stats, self._on_stats)]
        self.token = session.liveliness().declare_token(self.keys.explorer_alive)

    def publish(self, msg: SkeletonUpdate) -> None:
        with self.lock:
            self.latest = msg
        self.pub.put(encode(msg))

    def _on_snapshot(self, query: zenoh.Query) -> None:
        bus.serve_snapshot(query, self.lock, self.counters, self.keys.run_id, self.latest)

    def _on_stats(self, query: zenoh.Query) -> None:
        with self.lock:
            msg = self.counters.stats("explorer")
        bus.reply(query, msg)

    def close(self) -> None:
        bus.undeclare_all(self.token, self.queryables, self.pub)
