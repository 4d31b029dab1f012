"""The voting arbiter (FORR, IV). Pure: the advisors' rulings and comments in, one decision out.

The panel (`services/advisors/panel.py`) gathers the advice: the tier-1 rulings in order up to
the first mandate the vetoes so far leave standing, else every ruling and every tier-3 comment.
Tier 1 decides if it can: the rulings are taken in order, their vetoes accumulate, and the
first mandate not vetoed (or binding: it stands against the vetoes, as the authors' GetOut
turn does) is the decision. Otherwise the tier-3 comments on the surviving
actions decide; each advisor's comments are normalised to [0, 10] (its lowest to 0, its
highest to 10, all-equal to 0), weighted, summed, and the highest total wins; ties are broken
by a seeded generator, so the same seed makes the same choices. With no surviving move (nothing,
or only the pause, survived) the robot pauses, and escapes if it is still stuck on the next
decision: it turns 90 degrees, which cannot collide (a turn is in place), whatever was vetoed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from services.advisors.base import Ruling
from shared.messages import Action


@dataclass(frozen=True)
class Decision:
    action: Action
    tier: int  # 1: a tier-1 mandate; 3: the vote; 0: no action survived (pause / escape)
    advisor: str  # who decided (tier 1), or "vote", or "fallback"
    reason: str
    vetoed: tuple[Action, ...] = ()
    totals: tuple[float, ...] = ()  # tier 3: the summed votes of the actions voted among, in order
    among: tuple[Action, ...] = ()  # tier 3 in stages: the actions the deciding vote was among (() = every survivor)


def normalise(comments: np.ndarray) -> np.ndarray:
    c = np.asarray(comments, dtype=np.float64)
    lo, hi = float(c.min()), float(c.max())
    if not np.isfinite(lo) or not np.isfinite(hi) or hi - lo <= 1e-12:
        return np.zeros_like(c)
    return 10.0 * (c - lo) / (hi - lo)


def normalised(rows: np.ndarray) -> np.ndarray:
    """`normalise` of each row of a 2-D array (the same floats, in one pass)."""
    lo, hi = rows.min(axis=1), rows.max(axis=1)
    flat = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo <= 1e-12)
    span = np.where(flat, 1.0, hi - lo)
    out = 10.0 * (rows - np.where(flat, 0.0, lo)[:, None]) / span[:, None]
    out[flat] = 0.0
    return out


class Arbiter:
    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.stuck = 0  # consecutive decisions with no surviving action

    def resolve(self, actions: list[Action], rulings: list[tuple[str, Ruling]],
                comments: list[tuple[float, np.ndarray]], big_turn: int,
                stages: tuple[frozenset[str], ...] = ()) -> Decision:
        """Tier 1 in order (vetoes accumulate, the first mandate not vetoed decides), else the
        weighted vote over the surviving actions; `comments` hold one strength per action.

        With `stages` (sets of action kinds, `advisors.tier3_mode: alternate`) the vote is taken
        among the survivors of each stage's kinds in turn: a stage with no survivor but pause is
        passed over, and a pause that wins a stage before the last passes to the next (pause
        stands for "no turn" while choosing a heading, and only while a move of the next stage
        survives); the last stage leaves pause out, so it moves (a pause there looped: after a
        turn the short moves left lost to waiting, and the heading vote turned back); with no
        stage left, among every survivor."""
        vetoed: set[Action] = set()
        for name, ruling in rulings:
            vetoed |= set(ruling.vetoes)
            if ruling.mandate is not None and (ruling.binding or ruling.mandate not in vetoed):
                self.stuck = 0
                return Decision(ruling.mandate, 1, name, ruling.reason, tuple(sorted(vetoed, key=str)))
        keep = [k for k, a in enumerate(actions) if a not in vetoed]
        if all(actions[k].kind == "pause" for k in keep):  # standing still is no way out either
            self.stuck += 1
            if self.stuck == 1:
                return Decision(Action("pause", 0), 0, "fallback", "no move survived tier 1: pause")
            return Decision(Action("left", big_turn), 0, "fallback", "still no action: escape by turning about")
        self.stuck = 0
        vetoes = tuple(sorted(vetoed, key=str))
        for n, kinds in enumerate(stages):
            among = [k for k in keep if actions[k].kind in kinds]
            if n == len(stages) - 1 or not any(actions[k].kind in stages[n + 1] and actions[k].kind != "pause"
                                               for k in keep):
                among = [k for k in among if actions[k].kind != "pause"]  # the last stage moves; no waiting
            if not among:
                continue
            d = self._vote(actions, among, comments, vetoes)
            if d.action.kind != "pause" or n == len(stages) - 1:
                return replace(d, among=tuple(actions[k] for k in among),
                               reason=f"{d.reason} among {'/'.join(sorted(kinds))}")
        return self._vote(actions, keep, comments, vetoes)

    def _vote(self, actions: list[Action], keep: list[int], comments: list[tuple[float, np.ndarray]],
              vetoes: tuple[Action, ...]) -> Decision:
        survivors = [actions[k] for k in keep]
        totals = np.zeros(len(keep))
        if comments:  # every advisor's comments normalised at once (`normalise`, row by row), summed in order
            rows = normalised(np.stack([np.asarray(c, dtype=np.float64)[keep] for _, c in comments]))
            for (weight, _), row in zip(comments, rows):
                totals += weight * row
        best = np.flatnonzero(totals >= totals.max() - 1e-9)
        k = int(best[0]) if len(best) == 1 else int(self.rng.choice(best))
        return Decision(survivors[k], 3, "vote", f"{len(best)} tied at {totals.max():.2f}" if len(best) > 1
                        else f"won with {totals.max():.2f}", vetoes, tuple(float(v) for v in totals))
