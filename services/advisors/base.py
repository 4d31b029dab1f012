"""The advisor contract (FORR, IV): what every advisor sees, and how it answers.

An advisor is a small class in its own module, registered by name with `@register`. The config
lists which advisors run and their weights; the arbiter never names one.

- Tier 1 advisors (`tier = 1`) are rules consulted in order: `rule(situation)` returns a
  `Ruling` that may *mandate* an action (the first surviving mandate decides) and may *veto*
  actions (vetoes accumulate).
- Tier 3 advisors (`tier = 3`) vote: `comment(situation, actions)` returns one strength per
  action (any scale; the arbiter normalises each advisor's comments to [0, 10]).

Everything an advisor needs is in the `Situation`: the view, the target, the plan's waypoints,
what the robot did recently and the skeleton, plus each candidate action's predicted outcome.
Advisors do no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, ClassVar

import numpy as np

from shared.config import Config
from shared.geometry import wrap_angle
from shared.messages import Action, View
from shared.perception import free_distances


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
    view: View
    target: tuple[float, float]
    config: Config
    actions: list[Action]
    outcomes: list[Outcome]
    waypoints: list[tuple[float, float]] = field(default_factory=list)  # the plan, in order
    next_waypoint: int = 0  # index of the first unvisited waypoint
    previous: Action | None = None  # the action that led to this view
    recent: list[tuple[float, float]] = field(default_factory=list)  # recent positions, oldest first
    regions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # skeleton (x, y, radius)
    step_in_task: int = 0
    sensed: object | None = None  # the robot's own occupancy (`SensedMap`), when the navigator keeps one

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


class Advisor:
    name: ClassVar[str] = ""
    tier: ClassVar[int] = 3

    def __init__(self, config: Config):
        self.config = config

    def rule(self, s: Situation) -> Ruling:  # tier 1
        return Ruling()

    def comment(self, s: Situation, actions: list[Action]) -> np.ndarray:  # tier 3
        return np.zeros(len(actions))


REGISTRY: dict[str, type[Advisor]] = {}


def register(name: str) -> Callable[[type[Advisor]], type[Advisor]]:
    def wrap(cls: type[Advisor]) -> type[Advisor]:
        if name in REGISTRY:
            raise ValueError(f"advisor {name!r} registered twice")
        cls.name = name
        REGISTRY[name] = cls
        return cls
    return wrap


def action_set(config: Config) -> list[Action]:
    """Every action of the configured set: forward sizes, left and right rotations, pause."""
    a = config.actions
    return ([Action("forward", k) for k in range(len(a.forward_m))]
            + [Action("left", k) for k in range(len(a.rotate_rad))]
            + [Action("right", k) for k in range(len(a.rotate_rad))] + [Action("pause", 0)])


def predict(view: View, actions: list[Action], config: Config) -> list[Outcome]:
    """Each action's outcome from the view: a forward move ends where the body would touch a hit
    point (blocked when that is short of the full move); a turn rotates in place."""
    p = view.pose
    ahead = float(free_distances(view, config.robot.radius_m, np.array([0.0]))[0])
    out = []
    for a in actions:
        if a.kind == "forward":
            want = config.actions.forward_m[a.size]
            moved = max(0.0, min(want, ahead - 0.05))
            out.append(Outcome(p.x + moved * math.cos(p.theta), p.y + moved * math.sin(p.theta), p.theta,
                               moved, moved < want))
        elif a.kind in ("left", "right"):
            sign = 1.0 if a.kind == "left" else -1.0
            th = wrap_angle(p.theta + sign * config.actions.rotate_rad[a.size])
            out.append(Outcome(p.x, p.y, th, 0.0, False))
        else:
            out.append(Outcome(p.x, p.y, p.theta, 0.0, False))
    return out
