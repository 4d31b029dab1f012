"""The advisors together, as one service core: a decision's request and view in, every ruling
and comment out. Pure (no I/O); the advisors node is a thin Zenoh adapter around it, and a run
in one process calls it directly, so both wirings consult the same code.

The panel keeps what the advisors learn from the views themselves (the sensed map FindAWay
routes through): `observe` every view, in order, from the first one on.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from shared.config import AdvisorEntry, Config, validate
from shared.messages import Action, AdviseReply, AdviseRequest, CommentMsg, RulingMsg, View
from shared.spatial import SpatialModel

from .base import Advisor, Body, Ruling, Situation, action_set, predict
from ._forms import expected_outcomes, heading_first
from .registry import advisor_class
from .sensed import SensedMap


def sensed_map(config: Config, bounds) -> SensedMap | None:
    """The robot's own occupancy grid, or None where the config keeps none (the paper's profile)."""
    a = config.advisors
    return (SensedMap(bounds, a.sensed_cell_m, clearance_m=a.sensed_clearance_m, unknown_cost=a.sensed_unknown_cost,
                      occupied_ratio=a.sensed_occupied_ratio, keep_marks_after=a.sensed_keep_marks_after,
                      unmark_passed=a.sensed_unmark_passed)
            if a.sensed_map else None)


def body_of(config: Config) -> Body:
    return Body(config.robot.radius_m, tuple(config.actions.forward_m), tuple(config.actions.rotate_rad),
                config.robot.move_margin_m)


def situation(view: View, target: tuple[float, float], config: Config, actions: list[Action] | None = None,
              **kw) -> Situation:
    """The situation of `view` with every action of the config predicted (`kw`: the rest)."""
    body = body_of(config)
    actions = action_set(body) if actions is None else actions
    return Situation(view, target, body, actions, predict(view, actions, body), config.navigation.reached_within_m,
                     config.advisors.waypoint_visited_m, **{"steer": config.advisors.steer, **kw})


def situation_for(req: AdviseRequest, view: View, config: Config, actions: list[Action],
                  sensed: SensedMap | None, model: SpatialModel | None = None) -> Situation:
    regions = np.frombuffer(req.regions, dtype="<f8").reshape(-1, 3) if req.regions else np.zeros((0, 3))
    return situation(view, (req.target.x, req.target.y), config, actions,
                     waypoints=req.waypoint_list(), next_waypoint=req.next_waypoint,
                     previous=view.action, recent=req.recent_list(), regions=regions,
                     step_in_task=req.step_in_task, sensed=sensed, model=model)


def voters_situation(s: Situation, config: Config) -> Situation:
    """The situation the tier-3 voters comment on: with `advisors.voters_aim_at: waypoint`, the
    plan's next unvisited waypoint stands for the target while there is one (IV: waypoints are
    "intermediate subgoals on the way to a target"); tier 1 keeps the task's own target."""
    if config.advisors.voters_aim_at == "waypoint" and s.next_waypoint < len(s.waypoints):
        s = replace(s, target=tuple(s.waypoints[s.next_waypoint]))
    mode = config.advisors.tier3_mode
    if mode != "ours":  # the authors' expected positions (services.advisors._forms)
        heading = mode == "alternate" and heading_first(s.previous)
        s = replace(s, outcomes=expected_outcomes(s, pause_looks_ahead=heading), expect="authors")
    return s


def build(entry: AdvisorEntry, where: str = "advisor") -> Advisor:
    """The advisor a config entry names, with its parameters, answering to the entry's name."""
    advisor = advisor_class(entry.cls, where)(entry.params)
    advisor.name = entry.name
    return advisor


def load_advisors(config: Config) -> tuple[list[Advisor], list[tuple[Advisor, float]]]:
    """(tier-1 advisors in config order, [(tier-3 advisor, weight)]); a ConfigError names any
    entry that cannot be built."""
    a = validate(config).advisors
    return ([build(e, f"advisors.tier1.{e.name}") for e in a.tier1],
            [(build(e, f"advisors.tier3.{e.name}"), float(e.weight)) for e in a.tier3])


def recent_needed(config: Config) -> int:
    """How many recent positions each decision's request carries: `advisors.recent_positions`,
    or more when an advisor the config lists looks further back."""
    a = config.advisors
    return max([a.recent_positions] + [advisor_class(e.cls).recent_needed(e.params) for e in a.tier1 + a.tier3])


class Panel:
    def __init__(self, config: Config, bounds, sensed: SensedMap | None = None):
        self.cfg = config
        self.tier1, self.tier3 = load_advisors(config)
        self.actions = action_set(config.actions)
        self.sensed = sensed if sensed is not None else sensed_map(config, bounds)
        self.model: SpatialModel | None = None  # what travel has taught (exits, doors, trails, conveyors)
        self.target: tuple[float, float] | None = None  # the target of the last request

    def learned(self, model: SpatialModel | None) -> None:
        """The spatial model travel has taught so far (a new version after each target): what
        every later decision's `Situation.model` carries."""
        self.model = model

    def observe(self, view: View) -> None:
        """Learn from a view (every view, in order; a repeated one changes nothing)."""
        if self.sensed is not None:
            self.sensed.observe(view)

    def advise(self, req: AdviseRequest, view: View) -> AdviseReply:
        """The tier-1 rulings in the configured order up to the first mandate that the vetoes so
        far leave standing (it decides: later rulings could not change that), else every tier-1
        ruling and every tier-3 comment on every action. FORR consults advisors this way, and it
        spares the costly ones (FindAWay's searches) on the decisions a cheaper rule settles.
        Both wirings ask this panel, so both consult the same advisors on the same decisions.
        A request that asks about enclosure (`enclosure_m`) whose target the seen walls enclose
        gets `enclosed` and no advice."""
        self.observe(view)
        self._new_target((req.target.x, req.target.y))
        if (req.enclosure_m > 0.0 and self.sensed is not None
                and self.sensed.enclosed((view.pose.x, view.pose.y), (req.target.x, req.target.y), req.enclosure_m,
                                         max(0.0, self.cfg.robot.radius_m - self.cfg.advisors.enclosure_margin_m))):
            return AdviseReply(ok=True, step=view.step, enclosed=True)
        s = situation_for(req, view, self.cfg, self.actions, self.sensed, self.model)
        rulings, vetoed = [], frozenset()
        for adv in self.tier1:
            s.vetoed = vetoed  # what the rules before this one vetoed
            r = adv.rule(s)
            rulings.append(RulingMsg(adv.name, r.mandate, sorted(r.vetoes, key=str), r.reason, r.binding))
            if r.vetoes:
                vetoed = vetoed | r.vetoes
            if r.mandate is not None and (r.binding or r.mandate not in vetoed):
                return AdviseReply(ok=True, step=view.step, rulings=rulings, comments=[])
        s = voters_situation(s, self.cfg)
        comments = [CommentMsg(adv.name, np.asarray(adv.comment(s, self.actions), dtype="<f8").tobytes())
                    for adv, _ in self.tier3]
        return AdviseReply(ok=True, step=view.step, rulings=rulings, comments=comments)

    def _new_target(self, target: tuple[float, float]) -> None:
        """A new target forgets spots marked too tight before it (`advisors.sensed_forget_at_new_target`):
        a mark is one approach's failure, and the new target's way may meet the spot from another side."""
        if target == self.target:
            return
        begun = self.target is not None
        self.target = target
        which = self.cfg.advisors.sensed_forget_at_new_target
        if begun and self.sensed is not None and which != "none" and self.sensed.blocked.any():
            self.sensed.forget_blocks(keep_wedged=which == "predicted")
            self.sensed.blocks += 1  # the ways may have changed: every field made before is stale


def rulings_of(reply: AdviseReply) -> list[tuple[str, Ruling]]:
    return [(r.advisor, Ruling(r.mandate, frozenset(r.vetoes), r.reason, r.binding)) for r in reply.rulings]


def comments_of(reply: AdviseReply, config: Config) -> list[tuple[float, np.ndarray]]:
    """(weight, strengths) per tier-3 advisor the config names; advisors missing from the reply
    are left out (the arbiter decides with what it has)."""
    weights = {e.name: e.weight for e in config.advisors.tier3}
    return [(float(weights[c.advisor]), np.frombuffer(c.values, dtype="<f8")) for c in reply.comments
            if c.advisor in weights]
