"""Wiring the explorer to a simulator, in one process or over Zenoh, and the run's JSON.

`explore(sim, explorer)` is the lock-step loop both wirings share: the same cores, the same
decisions, whether `sim` is a `LocalSim` or a `SimClient` talking to a simulator process.
"""

from __future__ import annotations

import collections
import time
from typing import Callable

import numpy as np

from shared.messages import Action, Pose, View
from worlds.model import World

from .core import HLCExplorer, skeleton_message
from .evaluate import score


def explore(sim, explorer: HLCExplorer, start: Pose | None = None, seed: int = 0,
            after: Callable[[HLCExplorer, View, Action | None, list], None] | None = None,
            max_actions: int = 100_000, history: list[View] | None = None) -> View:
    """Reset the simulator and let HLC drive it until exploration ends. Returns the last view.

    `after(explorer, view, action, new_skeletons)` runs after each decision (logging, publishing).
    `history` (the simulator's episode so far, for an explorer that restarted): instead of a
    reset, those views are decided on again in order, each decision checked against the action
    that led to the next one, and exploration goes on from the last (or ends where it ended).
    """
    pending = list(history or [])
    view = pending.pop(0) if pending else sim.reset(start=start, seed=seed)
    for _ in range(max_actions):
        action = explorer.decide(view)
        if after is not None:
            after(explorer, view, action, explorer.drain_skeleton_updates())
        if action is None:
            break
        if pending:
            nxt = pending.pop(0)
            if nxt.step != view.step + 1 or nxt.action != action:
                raise RuntimeError(f"resuming: at step {view.step} the explorer decides {action}, but the episode "
                                   f"went on with {nxt.action} (step {nxt.step}): not this explorer's episode")
            view = nxt
        else:
            view = sim.act(view.step, action)
    return view


def result_json(world: World, explorer: HLCExplorer, last: View, wall_time_s: float, areas=None) -> dict:
    sk = explorer.skeleton
    out = {
        "world": world.name,
        "decisions": len(explorer.points),
        "sim_time_s": round(last.sim_time_s, 3),
        "distance_m": round(explorer.distance_m, 3),
        "passages": len(explorer.passages),
        "ended_by": explorer.ended_by,
        # the simulated time exploration took: the time limit, or less when no candidate remains
        "exploration_time_s": round(explorer.points[-1].sim_time_s if explorer.points else 0.0, 3),
        "candidates_left": len(explorer.candidates),
        "last_attempts": explorer.last_attempts,
        "skeleton": {"vertices": len(sk.regions), "edges": len(sk.edges), "version": sk.version},
        "wall_time_s": round(wall_time_s, 3),
        "time_by_phase_s": {k: round(v, 1) for k, v in sorted(explorer.time_by_phase.items())},
        "decisions_by_phase": dict(sorted(explorer.decisions_by_phase.items())),
    }
    out.update({k: (round(v, 4) if isinstance(v, float) else v)
                for k, v in score(world, explorer.grid, sk, np.asarray(explorer.path),
                                                     explorer.x.stretch_min_m, areas).items()})
    g = explorer.grid
    out["passage_cells"] = [[*(round(v, 2) for v in g.centre((i, j))), int(k)] for i, j, k in g.passage_cells()]
    out["obstructed_cells"] = [[round(v, 2) for v in g.centre((i, j))] for i, j in g.obstructed_cells()]
    out["regions"] = [[round(r.x, 3), round(r.y, 3), round(r.radius, 3)] for r in sk.regions]
    out["edges"] = [[e.a, e.b, round(e.distance, 3)] for e in sk.edges.values()]
    when = {pt.step: pt.sim_time_s for pt in explorer.points}
    cells = collections.Counter(int(k) for _, _, k in g.passage_cells())
    out["passage_log"] = [{"passage": p.number, "length_m": round(p.length_m, 2), "decisions": len(p.steps),
                           "ended_by": p.ended_by, "cells": cells.get(p.number, 0),
                           "began_s": round(when.get(p.steps[0], 0.0), 1) if p.steps else None,
                           "ended_s": round(when.get(p.steps[-1], 0.0), 1) if p.steps else None}
                          for p in explorer.passages.values()]
    return out


class Timer:
    def __enter__(self):
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.elapsed = time.perf_counter() - self.t0


def run_exploration(sim, cfg, run_id: str, seed: int = 0, recording=None, publisher=None,
                    start: Pose | None = None, history: list[View] | None = None):
    """Explore with either wiring; log to Rerun and publish skeleton versions when given.

    Returns (explorer, last view, wall seconds).
    """
    from .show import ExplorerLog

    info = sim.info()
    core = HLCExplorer(info.bounds, cfg)
    elog = ExplorerLog(recording, cfg.robot.radius_m) if recording is not None else None

    def after(explorer, view, action, updates):
        if elog is not None:
            elog.after_decision(explorer, view, action, bool(updates))
        if publisher is not None:
            publisher.counters.step = view.step
            for sk in updates:
                publisher.publish(skeleton_message(run_id, sk, view.step, view.sim_time_s, explorer=explorer,
                                                   laser=view))

    with Timer() as timer:
        last = explore(sim, core, start=start, seed=seed, after=after, history=history)
    if publisher is not None:
        publisher.publish(skeleton_message(run_id, core.skeleton, last.step, last.sim_time_s, final=True,
                                           explorer=core, laser=last))
    return core, last, timer.elapsed


def grid_digest(grid) -> str:
    """A digest of the passage grid (every passage cell with its passage, every obstructed cell):
    two explorers that built the same grid give the same digest."""
    import hashlib

    h = hashlib.sha256()
    h.update(np.ascontiguousarray(grid.passage_cells(), dtype="<i8").tobytes())
    h.update(np.ascontiguousarray(grid.obstructed_cells(), dtype="<i8").tobytes())
    return h.hexdigest()
