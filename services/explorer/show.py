"""What the explorer shows in Rerun: the robot and its scan at each decision, the passage grid,
the candidates and the skeleton as they change. Both wirings (in one process and the explorer
node) log through `ExplorerLog`, so both recordings show the same thing.
"""

from __future__ import annotations

import numpy as np

from shared.logging import CANDIDATE, CANDIDATES, EXPLORER_EVENTS, Recording
from shared.messages import Action, View

from .core import HLCExplorer
from .figures import passage_colour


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
        if action is None:  # what is drawn under model/ from here on is what exploration left
            rec.exploration_ended(p.x, p.y, core.ended_by or "done")

    def model(self, core: HLCExplorer) -> None:
        g = core.grid
        cells = g.passage_cells()
        centres = g.centres(cells)
        colours = np.array([passage_colour(int(k)) for k in cells[:, 2]]).reshape(-1, 4)
        colours[:, 3] = 110  # the floor: faint, behind the skeleton and the robot
        obs = g.obstructed_cells()
        obs_c = g.centres(obs)
        self.rec.passage_grid(centres, colours, obs_c, g.cell)
        current = core.passages.get(core.current_passage)
        self.rec.stretches(CANDIDATE, [(current.candidate.stretch.start, current.candidate.stretch.end)]
                           if current else [])
        self.rec.stretches(CANDIDATES, [(c.stretch.start, c.stretch.end) for c in core.candidates],
                           colour=(160, 160, 255, 110), faint=True)
        sk = core.skeleton
        edges = [[(sk.regions[e.a].x, sk.regions[e.a].y), e.endpoint_a, e.endpoint_b,
                  (sk.regions[e.b].x, sk.regions[e.b].y)] for e in sk.edges.values()]
        self.rec.skeleton(sk.centres(), edges)
