"""The advisors together, as one service core: a decision's request and view in, every ruling
and comment out. Pure (no I/O); the advisors node is a thin Zenoh adapter around it, and a run
in one process calls it directly, so both wirings consult the same code.

The panel keeps what the advisors learn from the views themselves (the sensed map FindAWay
routes through): `observe` every view, in order, from the first one on.
"""

from __future__ import annotations

import numpy as np

from shared.config import Config
from shared.messages import Action, AdviseReply, AdviseRequest, CommentMsg, RulingMsg, View

from . import load_advisors
from .base import Ruling, Situation, action_set, predict
from .sensed import SensedMap


def sensed_map(config: Config, bounds) -> SensedMap:
    a = config.advisors
    return SensedMap(bounds, a.sensed_cell_m, clearance_m=a.sensed_clearance_m)


def situation_for(req: AdviseRequest, view: View, config: Config, actions: list[Action],
                  sensed: SensedMap | None) -> Situation:
    regions = np.frombuffer(req.regions, dtype="<f8").reshape(-1, 3) if req.regions else np.zeros((0, 3))
    return Situation(view=view, target=(req.target.x, req.target.y), config=config, actions=actions,
                     outcomes=predict(view, actions, config),
                     waypoints=[(w.x, w.y) for w in req.waypoints], next_waypoint=req.next_waypoint,
                     previous=view.action, recent=[(q.x, q.y) for q in req.recent], regions=regions,
                     step_in_task=req.step_in_task, sensed=sensed)


class Panel:
    def __init__(self, config: Config, bounds, sensed: SensedMap | None = None):
        self.cfg = config
        self.tier1, self.tier3 = load_advisors(config)
        self.actions = action_set(config)
        self.sensed = sensed if sensed is not None else sensed_map(config, bounds)

    def observe(self, view: View) -> None:
        """Learn from a view (every view, in order; a repeated one changes nothing)."""
        self.sensed.observe(view)

    def advise(self, req: AdviseRequest, view: View) -> AdviseReply:
        """The tier-1 rulings in the configured order up to the first mandate that the vetoes so
        far leave standing (it decides: later rulings could not change that), else every tier-1
        ruling and every tier-3 comment on every action. FORR consults advisors this way, and it
        spares the costly ones (FindAWay's searches) on the decisions a cheaper rule settles.
        Both wirings ask this panel, so both consult the same advisors on the same decisions."""
        self.observe(view)
        s = situation_for(req, view, self.cfg, self.actions, self.sensed)
        rulings, vetoed = [], set()
        for adv in self.tier1:
            r = adv.rule(s)
            rulings.append(RulingMsg(adv.name, r.mandate, sorted(r.vetoes, key=str), r.reason))
            vetoed |= set(r.vetoes)
            if r.mandate is not None and r.mandate not in vetoed:
                return AdviseReply(ok=True, step=view.step, rulings=rulings, comments=[])
        comments = [CommentMsg(adv.name, np.asarray(adv.comment(s, self.actions), dtype="<f8").tobytes())
                    for adv, _ in self.tier3]
        return AdviseReply(ok=True, step=view.step, rulings=rulings, comments=comments)


def rulings_of(reply: AdviseReply) -> list[tuple[str, Ruling]]:
    return [(r.advisor, Ruling(r.mandate, frozenset(r.vetoes), r.reason)) for r in reply.rulings]


def comments_of(reply: AdviseReply, config: Config) -> list[tuple[float, np.ndarray]]:
    """(weight, strengths) per tier-3 advisor the config names; advisors missing from the reply
    are left out (the arbiter decides with what it has)."""
    weights = dict(zip(config.advisors.tier3, config.advisors.weights))
    return [(float(weights[c.advisor]), np.frombuffer(c.values, dtype="<f8")) for c in reply.comments
            if c.advisor in weights]
