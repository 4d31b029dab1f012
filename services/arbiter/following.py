"""What the controller of a task learns from the views before it travels: every position (the
exploration path, from which travel learns its regions) and the robot's own sensed map.

Pure: the arbiter node feeds it the views it follows on `sim/view` (and, restarted, the
simulator's history); the in-process wiring (`run.explore`) feeds it the views it produces.
"""

from __future__ import annotations

import numpy as np


def path_length(path: list[tuple[float, float]]) -> float:
    p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


class Followed:
    """The path and the sensed map, from the views in step order."""

    def __init__(self, sensed):
        self.sensed = sensed
        self.path: list[tuple[float, float]] = []
        self.last = None  # the newest view taken
        self.taken_upto = -1  # views up to this step came from a history: later copies are repeats

    def take(self, view) -> None:
        self.path.append((view.pose.x, view.pose.y))
        if self.sensed is not None:  # None: the config keeps no sensed map (advisors.sensed_map)
            self.sensed.observe(view)
        self.last = view

    def rebuild(self, history: list) -> None:
        """Every view of the episode so far (a restarted service), in order."""
        for view in history:
            self.take(view)
        if self.last is not None:
            self.taken_upto = self.last.step

    def observe(self, view) -> bool:
        """Take the next view; a repeat (one already taken) changes nothing and says False."""
        last = self.last
        if view.step <= self.taken_upto or (last is not None and view.step <= last.step and view.step != 0):
            return False
        self.take(view)
        return True

    def explored(self) -> tuple[float, float]:
        """What exploration cost: simulated seconds and metres travelled."""
        return (self.last.sim_time_s if self.last is not None else 0.0), path_length(self.path)
