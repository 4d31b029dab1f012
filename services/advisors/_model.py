"""What the advisors ask of the spatial model learned in travel (`shared.spatial`), kept per
model version: the model changes once a target is done, but the advisors ask every decision
(and `SpatialModel.dead_end` looks through every exit for each region it is asked about)."""

from __future__ import annotations

import numpy as np

from shared.spatial import SpatialModel

_LAST: dict[str, tuple] = {}  # what -> (model, version, exits, trails, answer): held, so an id is never reused


def _kept(what: str, model: SpatialModel, make):
    key = (model.version, len(model.exits), len(model.trails))
    last = _LAST.get(what)
    if last is not None and last[0] is model and last[1:4] == key:
        return last[4]
    answer = make(model)
    _LAST[what] = (model, *key, answer)
    return answer


def dead_ends(model: SpatialModel) -> frozenset[int]:
    """The regions `model.dead_end` names (only a region with exits can be one)."""
    return _kept("dead_ends", model, lambda m: frozenset(r for r in {e.region for e in m.exits} if m.dead_end(r)))


def markers(model: SpatialModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every trail's markers at once: (n, 2) positions, the trail each belongs to, and its
    index along that trail."""
    def make(m):
        pts = [(x, y, t, k) for t, trail in enumerate(m.trails) for k, (x, y) in enumerate(trail.markers)]
        a = np.array(pts, dtype=np.float64).reshape(-1, 4)
        return a[:, :2].copy(), a[:, 2].astype(int), a[:, 3].astype(int)
    return _kept("markers", model, make)


_DECISION: dict[str, tuple] = {}  # what -> (situation, key, answer): the decision asked last, held


def once_per_decision(what: str, s, key, make):
    """`make()` once per situation and key: both forms of an advisor ask the same question of
    one decision's situation (the panel gives every voter the same one)."""
    last = _DECISION.get(what)
    if last is not None and last[0] is s and last[1] == key:
        return last[2]
    answer = make()
    _DECISION[what] = (s, key, answer)
    return answer
