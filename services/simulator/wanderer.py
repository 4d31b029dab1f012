"""A scripted driver for the simulator until the real controller exists: a right-wall follower.

It keeps a wall on its right at about a metre, turns left when blocked ahead, and takes the
longest forward step the view allows. Pure: `decide(view) -> Action`.
"""

from __future__ import annotations

import numpy as np

from shared.config import Config
from shared.messages import Action, View


class Wanderer:
    def __init__(self, config: Config, seed: int = 0, wall_m: float = 1.0):
        self.config = config
        self.wall_m = wall_m
        self.rng = np.random.default_rng(seed)
        self.forward = config.actions.forward_m
        self.radius = config.robot.radius_m

    def _sector(self, view: View, centre: float, half: float) -> np.ndarray:
        a = view.angles()
        return view.ranges_array()[np.abs(a - centre) <= half]

    def decide(self, view: View) -> Action:
        front = self._sector(view, 0.0, np.radians(25))
        right = self._sector(view, -np.pi / 2, np.radians(10))
        ahead = float(front.min()) if front.size else view.range_max
        side = float(np.median(right)) if right.size else view.range_max
        if ahead < self.radius + 0.5:
            return Action("left", 2)  # blocked: turn away from the wall on the right
        if side > 2.5 * self.wall_m and self.rng.random() < 0.5:
            return Action("right", 1)  # lost the wall: bend back toward it
        if side < 0.6 * self.wall_m:
            return Action("left", 0)
        room = ahead - self.radius - 0.3
        fits = [i for i, d in enumerate(self.forward) if d <= room]
        return Action("forward", fits[-1]) if fits else Action("left", 1)
