"""Tiny worlds and plan-driving for the explorer's situation tests (HLC, paper section III)."""

from __future__ import annotations

import numpy as np

from services.explorer.core import HLCExplorer
from services.explorer.rooms import RoomClassifier
from services.explorer.run import explore
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared.config import Config
from shared.messages import View
from worlds.model import StartPose, World


def outline(*corners: tuple[float, float]) -> list[list[float]]:
    """Wall segments joining the corners in order (repeat the first corner to close it)."""
    return [[*corners[k], *corners[k + 1]] for k in range(len(corners) - 1)]


def world(name: str, segments: list[list[float]], start: StartPose) -> World:
    seg = np.array(segments, dtype=float)
    xs, ys = seg[:, [0, 2]], seg[:, [1, 3]]
    return World(name, seg, start, (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())))


def config(minutes: float = 3.0, **explorer) -> Config:
    cfg = Config()
    cfg.explorer.minutes = minutes
    for k, v in explorer.items():
        setattr(cfg.explorer, k, v)
    return cfg


def explored(w: World, cfg: Config, seed: int = 0) -> tuple[HLCExplorer, LocalSim, View]:
    sim = LocalSim(Simulator(w, cfg), "situation")
    explorer = HLCExplorer(w.bounds, cfg, RoomClassifier.default())
    last = explore(sim, explorer, seed=seed)
    return explorer, sim, last


def drive(sim: LocalSim, explorer: HLCExplorer, view: View, plan) -> View:
    """Run one of the explorer's plans (a generator of actions) against the simulator to its end."""
    try:
        action = next(plan)
        while True:
            view = sim.act(view.step, action)
            explorer._record(view)
            action = plan.send(view)
    except StopIteration:
        return view
