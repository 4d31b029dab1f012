"""A scripted driver for the simulator until the real controller exists: a free-space wanderer.

It drives forward with the longest step the view allows, and when the way ahead closes (or, now
and then, at random) it turns toward the most open of the headings it can reach with one
rotation, never straight back the way it just turned. Pure and seeded: `decide(view) -> Action`.
"""

from __future__ import annotations

import numpy as np

from shared.config import Config
from shared.messages import Action, View
from shared.perception import free_distances


class Wanderer:
    def __init__(self, config: Config, seed: int = 0, slack_m: float = 0.05, open_m: float = 1.0,
                 curiosity: float = 0.08):
        self.forward = config.actions.forward_m
        self.rotations = config.actions.rotate_rad
        self.radius = config.robot.radius_m + slack_m
        self.margin = config.robot.move_margin_m
        self.open_m = open_m
        self.curiosity = curiosity
        self.rng = np.random.default_rng(seed)
        self.last_turn = ""

    def decide(self, view: View) -> Action:
        headings = np.array([0.0, *self.rotations, *(-r for r in self.rotations)])
        free = free_distances(view, self.radius, headings)
        curious = self.rng.random() < self.curiosity
        if free[0] >= self.open_m and not curious:
            self.last_turn = ""
            fits = [i for i, d in enumerate(self.forward) if d <= free[0] - self.margin]
            return Action("forward", fits[-1])
        # score each turn by its free distance, a little noise breaks ties the same way per seed
        n = len(self.rotations)
        options = [("left", i) for i in range(n)] + [("right", i) for i in range(n)]
        scores = free[1:] + 0.1 * self.rng.random(len(options))
        for k, (kind, _) in enumerate(options):
            if self.last_turn and kind != self.last_turn:
                scores[k] -= 0.5  # do not undo the previous turn
        kind, size = options[int(np.argmax(scores))]
        self.last_turn = kind
        return Action(kind, size)
