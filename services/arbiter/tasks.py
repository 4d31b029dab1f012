"""Tasks (V): an ordered list of targets, each reached within 750 actions or failed, the next one
starting from the final pose, with the skeleton learned during travel. Pure: views in, actions out.

`Navigator` decides one target at a time: at the target's start it asks the skeleton planner
for a plan; at every decision it builds the `Situation` (view, target, plan, recent poses,
skeleton) and lets the arbiter decide between the advisors. After each target, the decision
points of its travel become regions (passage 0) and the skeleton's edges are rebuilt from the
whole trajectory: later targets plan in a richer model. SemaFORR-A is the same with an empty
skeleton at the start (no exploration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from services.advisors.base import Situation, action_set, predict
from services.arbiter.core import Arbiter, Decision
from services.explorer.skeleton import Region, Skeleton, build_skeleton, grow_regions
from services.planner.core import Plan, SkeletonPlanner
from shared.config import Config
from shared.messages import Action, EdgeMsg, RegionMsg, SkeletonUpdate, View


@dataclass
class TargetRecord:
    target: tuple[float, float]
    reached: bool = False
    actions: int = 0
    time_s: float = 0.0
    distance_m: float = 0.0
    reason: str = ""
    plan_regions: int = 0
    plan_rules: tuple[str, str] = ("", "")
    tiers: dict[int, int] = field(default_factory=dict)
    collisions: int = 0


class Navigator:
    def __init__(self, config: Config, tier1, tier3, seed: int = 0, skeleton: Skeleton | None = None,
                 path: list[tuple[float, float]] | None = None, views: dict[int, tuple[float, np.ndarray]] | None = None):
        self.cfg = config
        self.tier1, self.tier3 = tier1, tier3
        self.arbiter = Arbiter(seed)
        self.planner = SkeletonPlanner(config.planner)
        self.actions = action_set(config)
        self.regions: list[Region] = list(skeleton.regions) if skeleton else []
        self.skeleton = skeleton or Skeleton()
        self.path: list[tuple[float, float]] = list(path or [])
        self.views: dict[int, tuple[float, np.ndarray]] = dict(views or {})  # step -> (theta, ranges)
        self.laser = None
        self.records: list[TargetRecord] = []
        self.plan: Plan | None = None
        self.next_waypoint = 0
        self._record: TargetRecord | None = None
        self._start_view: View | None = None
        self._last: View | None = None
        self._travel: list[tuple[float, float, float, int]] = []  # this target's decision points
        self.decisions_by_tier: dict[int, int] = {}
        self.last_decision: Decision | None = None

    # -- the model --------------------------------------------------------------------------------

    def skeleton_update(self, run_id: str = "") -> SkeletonUpdate:
        sk = self.skeleton
        regions = []
        for r in sk.regions:
            theta, ranges = self.views.get(r.step, (0.0, None))
            regions.append(RegionMsg(r.x, r.y, r.radius, r.passage, theta,
                                     ranges.astype("<f4").tobytes() if ranges is not None else b""))
        laser = self.laser
        return SkeletonUpdate(run_id, sk.version, 0, 0.0, regions,
                              [EdgeMsg(e.a, e.b, e.distance, *e.endpoint_a, *e.endpoint_b) for e in sk.edges.values()],
                              False, laser.angle_min if laser else 0.0, laser.angle_increment if laser else 0.0,
                              laser.range_max if laser else 0.0)

    def learn(self) -> None:
        """IV: the travel's decision points become regions; edges come from the whole trajectory."""
        if self._travel:
            pts = np.array([[x, y, c] for x, y, c, _ in self._travel])
            x = self.cfg.explorer
            self.regions = grow_regions(self.regions, pts, 0, x.region_min_radius_m, x.region_max_radius_m,
                                        steps=[s for *_, s in self._travel])
            self._travel = []
        if len(self.path) >= 2:
            self.skeleton = build_skeleton(self.skeleton, list(self.regions), np.asarray(self.path))

    # -- one target at a time ------------------------------------------------------------------------

    def begin(self, target: tuple[float, float], view: View) -> Plan | None:
        """Start a target: plan on the newest skeleton (None when there is no plan)."""
        self.laser = view
        self._record = TargetRecord(tuple(map(float, target)))
        self._start_view = self._last = view
        self.planner.update(self.skeleton_update())
        p = view.pose
        self.plan = self.planner.plan((p.x, p.y), target)
        self.next_waypoint = 0
        if self.plan is not None:
            self._record.plan_regions = len(self.plan.regions)
            self._record.plan_rules = (self.plan.start_rule, self.plan.target_rule)
        return self.plan

    def decide(self, view: View) -> Action | None:
        """The next action toward the current target, or None when the target is done."""
        rec, nav = self._record, self.cfg.navigation
        assert rec is not None, "begin() a target first"
        self._observe(view)
        p = view.pose
        if math.hypot(rec.target[0] - p.x, rec.target[1] - p.y) <= nav.reached_within_m:
            return self._end(view, True, "")
        if rec.actions >= nav.actions_per_target:
            return self._end(view, False, f"not reached within {nav.actions_per_target} actions")
        s = self._situation(view)
        decision = self.arbiter.decide(s, self.tier1, self.tier3)
        self.last_decision = decision
        rec.actions += 1
        rec.tiers[decision.tier] = rec.tiers.get(decision.tier, 0) + 1
        self.decisions_by_tier[decision.tier] = self.decisions_by_tier.get(decision.tier, 0) + 1
        return decision.action

    def _observe(self, view: View) -> None:
        p = view.pose
        last = self._last
        if last is not None and last.step != view.step:
            self._record.distance_m += math.hypot(p.x - last.pose.x, p.y - last.pose.y)
            self._record.collisions += int(view.collided)
        if not self.path or self.path[-1] != (p.x, p.y) or last is None or last.step != view.step:
            self.path.append((p.x, p.y))
            r = view.ranges_array()
            self.views[view.step] = (p.theta, np.array(r))
            self._travel.append((p.x, p.y, float(r.min()), view.step))
        self._last = view
        # waypoints passed stay passed (Enforcer heads for the next unvisited one)
        if self.plan is not None:
            wps, within = self.plan.waypoints, self.cfg.advisors.waypoint_visited_m
            while self.next_waypoint < len(wps) and math.dist(wps[self.next_waypoint], (p.x, p.y)) <= within:
                self.next_waypoint += 1

    def _situation(self, view: View) -> Situation:
        recent = self.path[-max(30, self.cfg.advisors.confined_decisions):]
        return Situation(view=view, target=self._record.target, config=self.cfg, actions=self.actions,
                         outcomes=predict(view, self.actions, self.cfg),
                         waypoints=list(self.plan.waypoints) if self.plan else [], next_waypoint=self.next_waypoint,
                         previous=view.action, recent=list(recent),
                         regions=np.array([[r.x, r.y, r.radius] for r in self.regions]).reshape(-1, 3),
                         step_in_task=self._record.actions)

    def _end(self, view: View, reached: bool, reason: str) -> None:
        rec = self._record
        rec.reached, rec.reason = reached, reason
        rec.time_s = view.sim_time_s - self._start_view.sim_time_s
        self.records.append(rec)
        self._record = None
        self.learn()
        return None
