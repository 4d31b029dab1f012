"""The advisor contract (FORR, IV): what every advisor sees, and how it answers.

An advisor is a small class in its own module, registered by name with `@register` (see
`registry`). The config lists which advisors run, with their weights and parameters; the
arbiter never names one. Two abstract tiers:

- `Rule` (tier 1): rules consulted in order. `rule(situation)` returns a `Ruling` that may
  *mandate* an action (the first surviving mandate decides) and may *veto* actions (vetoes
  accumulate).
- `Voter` (tier 3): `comment(situation, actions)` returns one strength per action, its vote (any
  scale; the arbiter normalises each advisor's comments to [0, 10] and weights them).

A class that implements neither is refused when it is registered or loaded, not silently
consulted for nothing.

Each advisor declares its own tuning as a nested `Params` dataclass (`shared.params.doc` fields
with units and ranges), and is built with them: `Greedy(params)`. Everything else it needs is in
the `Situation`: the view, the target, the plan's waypoints, what the robot did recently, the
skeleton, the robot's `Body` and each candidate action's predicted outcome. Advisors do no I/O.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np


from shared.geometry import wrap_angle
from shared.messages import Action, View
from shared.params import NoParams
from shared.spatial import SpatialModel
from shared.perception import free_distances


@dataclass(frozen=True)
class Body:
    """What every advisor knows of the robot: the disc's radius, its actions' sizes and the
    margin a forward move keeps short of a hit point (`robot.move_margin_m`)."""

    radius_m: float
    forward_m: tuple[float, ...]
    rotate_rad: tuple[float, ...]
    move_margin_m: float


@dataclass(frozen=True)
class Outcome:
    """Where an action would leave the robot, predicted from the current view alone."""

    x: float
    y: float
    theta: float
    moved_m: float
    blocked: bool  # a forward move the body could not complete in this view


@dataclass
class Situation:
    """One decision as the advisors see it: the view and what the arbiter knows beyond it, the
    robot's body and each candidate action's predicted outcome."""

    view: View
    target: tuple[float, float]
    body: Body
    actions: list[Action]
    outcomes: list[Outcome]
    reached_within_m: float  # navigation.reached_within_m: the target counts as reached this close
    waypoint_visited_m: float  # advisors.waypoint_visited_m: a waypoint counts as visited this close
    waypoints: list[tuple[float, float]] = field(default_factory=list)  # the plan, in order
    next_waypoint: int = 0  # index of the first unvisited waypoint
    previous: Action | None = None  # the action that led to this view
    recent: list[tuple[float, float]] = field(default_factory=list)  # recent positions, oldest first
    regions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # skeleton (x, y, radius)
    step_in_task: int = 0
    sensed: object | None = None  # the robot's own occupancy (`SensedMap`), when the navigator keeps one
    model: SpatialModel | None = None  # exits, doors, trails and conveyors learned in travel (shared.spatial)
    steer: str = "nearest"  # advisors.steer: how head_for heads for a point (services.advisors._steer)
    vetoed: frozenset = frozenset()  # the vetoes of the tier-1 rules consulted before this one
    expect: str = "ours"  # where the voters take each action to leave the robot: "ours" or "authors" (advisors.tier3_mode)

    @property
    def pose(self):
        return self.view.pose

    def target_distance(self) -> float:
        p = self.view.pose
        return math.hypot(self.target[0] - p.x, self.target[1] - p.y)


@dataclass(frozen=True)
class Ruling:
    mandate: Action | None = None
    vetoes: frozenset[Action] = frozenset()
    reason: str = ""
    binding: bool = False  # the mandate stands even when an earlier rule vetoed it (the authors' GetOut)


class Advisor(ABC):
    """What every advisor has: its name (the config entry's), its tier and its parameters."""

    name: str = ""  # the registered name; an instance answers to its config entry's name
    tier: ClassVar[int] = 0
    Params: ClassVar[type] = NoParams

    def __init__(self, params=None):
        self.params = params if params is not None else self.Params()

    @classmethod
    def recent_needed(cls, params) -> int:
        """How many recent positions this advisor looks back over (the requests carry at least
        `advisors.recent_positions`)."""
        return 0


class Rule(Advisor):
    """Tier 1: a rule that may mandate an action and may veto actions."""

    tier = 1

    @abstractmethod
    def rule(self, s: Situation) -> Ruling:
        ...


class Voter(Advisor):
    """Tier 3: comments on every action; its strengths are its vote."""

    tier = 3

    @abstractmethod
    def comment(self, s: Situation, actions: list[Action]) -> np.ndarray:
        ...


def action_set(a) -> list[Action]:
    """Every action of a set of sizes (`config.actions` or a `Body`): forward sizes, left and
    right rotations, pause."""
    return ([Action("forward", k) for k in range(len(a.forward_m))]
            + [Action("left", k) for k in range(len(a.rotate_rad))]
            + [Action("right", k) for k in range(len(a.rotate_rad))] + [Action("pause", 0)])


def predict(view: View, actions: list[Action], body: Body) -> list[Outcome]:
    """Each action's outcome from the view: a forward move ends the body's margin short of where
    it would touch a hit point (blocked when that is short of the full move); a turn rotates in
    place."""
    p = view.pose
    ahead = float(free_distances(view, body.radius_m, np.array([0.0]))[0])
    out = []
    for a in actions:
        if a.kind == "forward":
            want = body.forward_m[a.size]
            moved = max(0.0, min(want, ahead - body.move_margin_m))
            out.append(Outcome(p.x + moved * math.cos(p.theta), p.y + moved * math.sin(p.theta), p.theta,
                               moved, moved < want))
        elif a.kind in ("left", "right"):
            sign = 1.0 if a.kind == "left" else -1.0
            th = wrap_angle(p.theta + sign * body.rotate_rad[a.size])
            out.append(Outcome(p.x, p.y, th, 0.0, False))
        else:
            out.append(Outcome(p.x, p.y, p.theta, 0.0, False))
    return out
