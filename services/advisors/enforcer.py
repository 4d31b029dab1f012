"""Enforcer (tier 1): the plan's next unvisited waypoint is in sight, so go to it.

When one of the few waypoints after it is in sight too, it goes to the farthest such one: the
plan interleaves region centres, edge endpoints and midpoints about a metre apart, and a robot
that stops at each of them travels in 0.8 m steps.

With `hold_while_turning`, a waypoint it began to turn toward stays its aim while the robot turns
where it stands: a laser of 220 degrees brings later waypoints into sight as the robot turns,
and a plan that bends round the robot (a loop of the skeleton's edges) then had Enforcer turn
toward each new farthest one in turn, round and round, never moving (the paper profile with
Freight's body, GCWorld list 1, seed 0: 34 targets ended where the robot stood). The aim is let go
when the robot moves, the plan changes, or the waypoint leaves its sight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.params import doc

from .base import Rule, Ruling, Situation
from .registry import register
from ._steer import head_for, look_toward, next_unvisited, visible


@register("Enforcer")
class Enforcer(Rule):
    @dataclass
    class Params:
        skip_ahead: int = doc("how many waypoints past the next one may be headed for directly", ge=0, default=8)
        reach_slack_m: float = doc("a waypoint is in sight and reachable when the body's free run toward it gets "
                                   "this close to it", ge=0, default=0.3)
        hold_while_turning: bool = doc("keep heading for the waypoint it turned toward while the robot turns in "
                                       "place, rather than for whichever later one the turn brings into sight",
                                       default=False)

    def __init__(self, params=None):
        super().__init__(params)
        self._held: tuple | None = None  # (waypoints, index, x, y) of the last turn it mandated

    def _holding(self, s: Situation, k: int) -> int | None:
        """The waypoint it turned toward at the last decision, if the robot has only turned since
        (the same place, the same plan) and it is still ahead in the plan."""
        held, self._held = self._held, None
        if held is None or s.previous is None or s.previous.kind not in ("left", "right"):
            return None
        waypoints, j, x, y = held
        if waypoints != tuple(s.waypoints) or j < k or math.hypot(s.pose.x - x, s.pose.y - y) > 1e-3:
            return None
        return j

    def rule(self, s: Situation) -> Ruling:
        k = next_unvisited(s)
        if k >= len(s.waypoints):
            return Ruling()
        # the farthest of the next few waypoints in sight (a plan's waypoints lie about 1 m apart)
        ahead = range(min(len(s.waypoints), k + self.params.skip_ahead) - 1, k - 1, -1)
        held = self._holding(s, k) if self.params.hold_while_turning else None
        if held is not None:
            ahead = [held, *(j for j in ahead if j != held)]
        look_toward(s, [s.waypoints[j] for j in ahead])
        for j in ahead:
            seen, b, dist = visible(s, s.waypoints[j], self.params.reach_slack_m)
            if seen:
                action, why = head_for(s, b, dist)
                if action is not None:
                    if self.params.hold_while_turning and action.kind in ("left", "right"):
                        self._held = (tuple(s.waypoints), j, s.pose.x, s.pose.y)
                    return Ruling(mandate=action, reason=f"waypoint {j} in sight: {why}"
                                                         + (" (held while turning)" if j == held else ""))
        return Ruling()
