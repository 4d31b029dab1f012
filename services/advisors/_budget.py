"""How often a tier-1 rule has had its way about one thing (a waypoint, a door) in the current
target: a rescue that can fire only so many times for the same thing cannot loop.

A mandate counts once it is carried out: when the next decision the rule sees was reached by
the very action it mandated (a mandate another rule vetoed, or that an earlier rule's mandate
overtook, does not count)."""

from __future__ import annotations

from collections import Counter

from shared.messages import Action

from .base import Situation


class Budget:
    def __init__(self):
        self.target: tuple[float, float] | None = None
        self.used: Counter = Counter()
        self.pending: tuple[object, Action] | None = None

    def update(self, s: Situation) -> None:
        """Call first in each `rule`: count the last mandate if it was carried out; a new target
        starts afresh."""
        if s.target != self.target:
            self.target, self.used, self.pending = s.target, Counter(), None
        if self.pending is not None and s.previous == self.pending[1]:
            self.used[self.pending[0]] += 1
        self.pending = None

    def left(self, key, cap: int) -> bool:
        return self.used[key] < cap

    def spend(self, key, action: Action) -> None:
        self.pending = (key, action)
