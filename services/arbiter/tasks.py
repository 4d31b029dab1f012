"""Tasks (V): an ordered list of targets, each reached within 750 actions or failed, the next one
starting from the final pose, with the skeleton learned during travel. Pure: views in, actions out.

`Navigator` decides one target at a time: at the target's start it asks the skeleton planner
for a plan; at every decision it asks the advisors (an `AdviseRequest`: target, plan, recent
positions, skeleton) and lets the arbiter resolve their rulings and comments. The advisors and
the planner are injected: in one process they are the cores themselves, in the five-process
system they are Zenoh queries, and both go through the same messages. With no advice for a
decision (the advisors are gone) the robot pauses; each pause still costs an action, so a
target without advisors fails in bounded actions instead of stalling the run.

After each target, the decision points of its travel become regions (passage 0) and the
skeleton's edges are rebuilt from the whole trajectory: later targets plan in a richer model.
Beside the skeleton the Navigator learns the rest of the spatial model (`shared.spatial`: exits,
doors, trails, conveyors; `services.arbiter.learning`) and hands each new version to
`on_model` (the advisors: the panel itself in one process, `advisors/learned` over Zenoh)
before the next decision. SemaFORR-A is the same with an empty skeleton at the start (no
exploration).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from typing import Callable

from services.advisors.base import action_set
from services.advisors.panel import comments_of, recent_needed, rulings_of
from services.advisors.sensed import SensedMap, plan_legs
from services.advisors._forms import heading_first
from services.arbiter.core import Arbiter, Decision
from services.explorer.skeleton import (Region, Skeleton, build_skeleton, from_message, grow_regions,
                                       replace_regions, to_message)
from services.explorer.visibility import ProfileLayout, RegionProfiles
from services.planner.core import Plan, SkeletonPlanner
from shared.config import Config
from shared.messages import (Action, AdviseReply, AdviseRequest, LegsRequest, Point, SkeletonUpdate, View,
                             xy_bytes)
from shared.spatial import SpatialModel, Trail

from .learning import TargetPath, clean_trail, learn_model, merge_regions
from .shortcut import sensed_plan
from .stall import ProgressWatch, SpinWatch, retrace_waypoints


ENCLOSED_EVERY = 50  # how often (actions) a target is checked for being walled off in the sensed map
WAYPOINTS_AHEAD = 10  # how far along the plan a reached waypoint passes the ones before it
SPIN_AREA = 10  # a robot that spun in place retraces out of the area of its last this-many positions (GetOut's)


@dataclass
class TargetRecord:
    target: tuple[float, float]
    start: tuple[float, float] = (0.0, 0.0)  # where the robot stood when the target began
    reached: bool = False
    actions: int = 0
    time_s: float = 0.0
    distance_m: float = 0.0
    reason: str = ""
    plan_regions: int = 0
    plan_rules: tuple[str, str] = ("", "")
    waypoints: list[tuple[float, float]] = field(default_factory=list)  # the plan made at the start
    heading: float = 0.0  # the robot's heading at the start
    tiers: dict[int, int] = field(default_factory=dict)
    collisions: int = 0
    retraces: int = 0  # how often the robot stalled and retraced its trail (services.arbiter.stall)
    # which advisor decided: "mandate:<tier-1 advisor>" for each mandate it won, "vote:<tier-3 advisor>"
    # for each vote whose winner was that voter's own favourite among the surviving actions
    credits: dict[str, int] = field(default_factory=dict)


def skeleton_from_update(msg: SkeletonUpdate) -> tuple[Skeleton, dict[int, tuple[float, np.ndarray]]]:
    """The skeleton a message carries, and the view of each region (by the step it was built around)."""
    skeleton, views = from_message(msg)
    return skeleton, {r.step: v for r, v in zip(skeleton.regions, views) if v is not None}


Advise = Callable[[AdviseRequest, View], "AdviseReply | None"]
# a plan's (start legs, end legs) from whoever keeps the sensed map; None when there are none
Legs = Callable[[LegsRequest], "tuple[dict[int, float], dict[int, float]] | None"]


def credits_of(decision: Decision, actions: list[Action], reply: AdviseReply | None) -> list[str]:
    """Which advisors a decision credits: the tier-1 advisor whose mandate won ("mandate:NAME"),
    or each tier-3 voter whose own favourite among the surviving actions is the one the vote
    chose ("vote:NAME"; a voter that rated every survivor alike favours none). What a researcher
    reads to see which advisors carry a navigator."""
    if decision.tier == 1:
        return [f"mandate:{decision.advisor}"]
    if decision.tier != 3 or reply is None:
        return []
    vetoed = set(decision.vetoed)
    keep = ([actions.index(a) for a in decision.among] if decision.among
            else [k for k, a in enumerate(actions) if a not in vetoed])
    chosen = keep.index(actions.index(decision.action))
    out = []
    for c in reply.comments:
        v = np.frombuffer(c.values, dtype="<f8")[keep]
        if v.max() - v.min() > 1e-12 and v[chosen] >= v.max() - 1e-12:
            out.append(f"vote:{c.advisor}")
    return out


def plans_by_sensed_map(config: Config) -> bool:
    """Whether the navigator plans by the robot's sensed map (the plan's ends, the shortcut)."""
    nav = config.navigation
    return config.advisors.sensed_map and (nav.sensed_route or nav.plan_ends == "sensed")


class Navigator:
    def __init__(self, config: Config, advise: Advise, planner=None, seed: int = 0,
                 skeleton: SkeletonUpdate | None = None, path: list[tuple[float, float]] | None = None,
                 sensed: SensedMap | None = None, run_id: str = "run", bounds=None,
                 on_model: Callable[[SpatialModel], None] | None = None, legs: Legs | None = None):
        """`advise(request, view)`: the advisors' reply (None when there is none); `planner`: an
        object with `update(SkeletonUpdate)` and `plan(start, target) -> Plan | None` (default:
        the skeleton planner core); `skeleton`: the explorer's final skeleton (None: SemaFORR-A);
        `path`: every position the robot has had so far; `bounds`: the footprint (xmin, ymin,
        xmax, ymax) the conveyor grid covers; `on_model(model)`: told each new version of the
        spatial model learned in travel, right after the target that taught it; `legs(request)`:
        a plan's legs through the sensed map from whoever keeps it (`navigation.plan_ends:
        sensed`; None when there are none; default: from `sensed`, the one in this process)."""
        self.cfg = config
        self.advise = advise
        self.run_id = run_id
        self.arbiter = Arbiter(seed)
        self.planner = planner if planner is not None else SkeletonPlanner(config.planner)
        self.actions = action_set(config.actions)
        self.skeleton, self.views = skeleton_from_update(skeleton) if skeleton is not None else (Skeleton(), {})
        # planner.region_visibility: views: each region's visibility profile (the explorer's came as its views)
        self.profiles = (RegionProfiles({k: r for k, (_, r) in self.views.items()})
                         if config.planner.region_visibility == "views" else None)
        self.regions: list[Region] = list(self.skeleton.regions)
        self.path: list[tuple[float, float]] = list(path or [])
        self.missing_advice = 0
        self.plan_s: list[float] = []  # wall time of each plan (the query alone), for benchmarks
        self.update_s: list[float] = []  # ... and of handing the newest skeleton to the planner first
        self.decision_s: list[float] = []  # wall time of each decision (advice + arbitration), for benchmarks
        self.final_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.laser = None
        self.sensed = sensed  # the robot's own occupancy (the advisors' in one process; over Zenoh, for the shortcut)
        self.legs = legs if legs is not None else (self._legs_here if sensed is not None else None)
        self.records: list[TargetRecord] = []
        self.plan: Plan | None = None
        self.next_waypoint = 0
        self._record: TargetRecord | None = None
        self._start_view: View | None = None
        self._last: View | None = None
        self._travel: list[tuple[float, float, float, int]] = []  # this target's decision points
        self.decisions_by_tier: dict[int, int] = {}
        self.last_decision: Decision | None = None
        self.recent_positions = recent_needed(config)  # how many positions each request carries
        self._waypoints_packed: tuple = (None, b"")  # (plan, its packed waypoints): see _packed_waypoints
        self._regions_packed: tuple = (None, b"")  # (regions, packed): see _packed_regions
        self.last_credits: list[str] = []  # which advisors the last decision credits (`credits_of`)
        # the spatial model learned in travel beside the skeleton (services.arbiter.learning)
        self.bounds = bounds
        self.on_model = on_model
        self.model = SpatialModel()
        self.target_paths: list[np.ndarray] = []  # each finished target's positions (N, 2): its exits
        self.trails: list[Trail] = []
        self.learn_s: list[float] = []  # wall time of each target's learning (skeleton and model)
        self._trail: list[tuple[float, float, float, np.ndarray]] = []  # this target's (x, y, heading, ranges)
        self.watch = ProgressWatch(config.navigation.stall_decisions, config.navigation.progress_cell_m)
        self.spin = SpinWatch(config.navigation.spin_retrace_rad)

    # -- the model --------------------------------------------------------------------------------

    def skeleton_update(self, run_id: str = "") -> SkeletonUpdate:
        if self.profiles is not None:  # planner.region_visibility: views
            layout = ProfileLayout(float(self.laser.range_max)) if self.laser is not None else None
            return to_message(self.skeleton, run_id or self.run_id, self.profiles.view, laser=layout)
        return to_message(self.skeleton, run_id or self.run_id, self.views.get, laser=self.laser)

    def learn(self) -> None:
        """IV: the travel's decision points become regions; edges come from the whole trajectory;
        the target's path becomes a trail, and exits, doors and conveyors are learned again over
        the new regions (a new version of the model, handed to `on_model`)."""
        t0 = time.perf_counter()
        trail, before = self._trail, list(self.regions)
        if self._trail:
            self._learn_trail(self._record_target(), self._trail)
            self._trail = []
        if self._travel:
            pts = np.array([[x, y, c] for x, y, c, _ in self._travel])
            x = self.cfg.explorer
            steps = [s for *_, s in self._travel]
            if self.cfg.navigation.travel_regions == "replace":
                self.regions = replace_regions(self.regions, pts, x.region_min_radius_m, x.region_max_radius_m, steps)
            else:
                self.regions = grow_regions(self.regions, pts, 0, x.region_min_radius_m, x.region_max_radius_m,
                                            steps=steps)
            self._travel = []
        if self.cfg.navigation.merge_regions:
            self.regions = merge_regions(self.regions, self.cfg.navigation.merge_within_m)
        if self.profiles is not None:  # the target's views, in every region that holds them
            self.profiles.keep(before, self.regions)
            if trail:
                self.profiles.fold_views(self.regions, np.array([(x, y, t) for x, y, t, _ in trail]),
                                         np.stack([r for *_, r in trail]), self.laser)
        if len(self.path) >= 2:
            self.skeleton = build_skeleton(self.skeleton, list(self.regions), np.asarray(self.path))
        keep = {r.step for r in self.regions}
        self.views = {k: v for k, v in self.views.items() if k in keep}  # only the regions' views are needed
        self._learn_model()
        self.learn_s.append(time.perf_counter() - t0)

    def _record_target(self) -> tuple[float, float]:
        return self.records[-1].target if self.records else (0.0, 0.0)

    def _learn_trail(self, target: tuple[float, float], trail: list[tuple[float, float, float, np.ndarray]]) -> None:
        """A finished target's path: kept for its exits, and cleaned to a trail by its own views."""
        laser = self.laser
        xy = np.array([(x, y) for x, y, _, _ in trail], dtype=np.float64).reshape(-1, 2)
        tp = TargetPath(target, xy, np.array([t for _, _, t, _ in trail]), np.stack([r for *_, r in trail]),
                        laser.angle_min if laser is not None else 0.0,
                        laser.angle_increment if laser is not None else 1.0)
        self.target_paths.append(xy)
        self.trails.append(clean_trail(tp, self.cfg.robot.radius_m, self.cfg.navigation.trail_margin_m))

    def _learn_model(self) -> None:
        if not self.trails:
            return
        nav = self.cfg.navigation
        self.model = learn_model(len(self.trails), list(self.skeleton.regions), self.target_paths, self.trails,
                                 self.bounds, nav.door_gap_m, nav.conveyor_cell_m, self.skeleton.version,
                                 nav.reached_within_m if nav.conveyors_from_reached_only else None)
        if self.on_model is not None:
            self.on_model(self.model)

    def restore_model(self, targets: list[tuple[tuple[float, float], list[View]]]) -> None:
        """A restarted arbiter's model: each finished target's views (where it began to where it
        ended, from the simulator's history) learned again, in order, over the skeleton it took up
        (the same trails, and exits over the same regions, as the run before the restart had)."""
        for target, views in targets:
            if views:
                self.laser = views[0]
                self._learn_trail(target, [(v.pose.x, v.pose.y, v.pose.theta, np.array(v.ranges_array()))
                                           for v in views])
        self._learn_model()

    # -- one target at a time ------------------------------------------------------------------------

    def begin(self, target: tuple[float, float], view: View, plan: Plan | None = None,
              planned: bool = False) -> Plan | None:
        """Start a target: plan on the newest skeleton (None when there is no plan). With
        `planned`, `plan` is the plan made when the target began (a resumed task) instead."""
        self.laser = view
        self._record = TargetRecord(tuple(map(float, target)), (float(view.pose.x), float(view.pose.y)))
        self._start_view = self._last = view
        self._trail = [(view.pose.x, view.pose.y, view.pose.theta, np.array(view.ranges_array()))]
        t0 = time.perf_counter()
        self.planner.update(self.skeleton_update())
        p = view.pose
        t1 = time.perf_counter()
        self.plan = plan if planned else self._shortcut((p.x, p.y), target,
                                                             self._plan((p.x, p.y), tuple(map(float, target)), view.step))
        self.update_s.append(t1 - t0)
        self.plan_s.append(time.perf_counter() - t1)
        self.next_waypoint = 0
        self.watch.begin(0)
        self.spin.begin()
        if self.plan is not None:
            self._record.plan_regions = len(self.plan.regions)
            self._record.plan_rules = (self.plan.start_rule, self.plan.target_rule)
            self._record.waypoints = [(float(x), float(y)) for x, y in self.plan.waypoints]
        self._record.heading = float(p.theta)
        return self.plan

    def _plan(self, start: tuple[float, float], target: tuple[float, float], step: int = 0) -> Plan | None:
        """The planner's plan; with `navigation.plan_ends: sensed` its ends are the regions whose
        ways through the sensed map to the start and to the target, plus the way on the skeleton
        between them, cost least (the planner chooses, from the legs asked of `legs` at the view of `step`)."""
        nav = self.cfg.navigation
        if self.legs is None or nav.plan_ends != "sensed" or not self.skeleton.regions:
            return self.planner.plan(start, target)
        centres = np.array([[r.x, r.y] for r in self.skeleton.regions], dtype=np.float64)
        req = LegsRequest(self.run_id, step, Point(*start), Point(*target), xy_bytes(centres), 0.3,
                          0.8 * nav.reached_within_m, nav.plan_ends_margin_m)
        legs = self.legs(req)
        if legs is None:  # nobody to ask (the advisors gone): the paper's endpoint rules
            return self.planner.plan(start, target)
        return self.planner.plan(start, target, *legs)

    def _legs_here(self, req: LegsRequest) -> tuple[dict[int, float], dict[int, float]]:
        return plan_legs(self.sensed, (req.start.x, req.start.y), (req.target.x, req.target.y), req.centre_array(),
                         req.start_within_m, req.target_within_m, req.margin_m)

    def _shortcut(self, start: tuple[float, float], target: tuple[float, float], plan: Plan | None) -> Plan | None:
        """The sensed map's way instead of the plan when it is shorter (`services.arbiter.shortcut`)."""
        nav = self.cfg.navigation
        if self.sensed is None or not nav.sensed_route:
            return plan
        way = sensed_plan(self.sensed, start, tuple(map(float, target)), plan, nav.reached_within_m,
                          nav.sensed_route_spacing_m, nav.sensed_route_unseen_tail_m,
                          self.cfg.robot.radius_m + nav.sensed_route_margin_m, self.skeleton.version)
        return plan if way is None else way

    def resume(self, target: tuple[float, float], began: View, since: list[View], plan: Plan | None = None,
               planned: bool = False, tiers: dict[int, int] | None = None,
               credits: dict[str, int] | None = None) -> Plan | None:
        """Take up a target begun at view `began` (a restarted arbiter): `since` are the views
        after it, up to the robot's current one. The actions, distance, collisions, decision
        points and waypoints passed come from those views; the plan is the one made at `began`
        when it is given (`planned`), else one made afresh from where the robot is."""
        current = since[-1] if since else began
        if planned:
            self.begin(target, began, plan, planned=True)
        else:
            self.begin(target, current)
        rec = self._record
        rec.tiers = dict(tiers or {})
        rec.credits = dict(credits or {})
        decided = [began, *since][:-1]  # each view decided on so far (the current one is next)
        upto = len(self.path) - len(since)  # the path up to `began` (one position per view)
        for k, v in enumerate(decided):
            self._pass_waypoints(v.pose)
            self._watch_progress(v.pose, k, self.path[:upto + k])
        self._trail = [(v.pose.x, v.pose.y, v.pose.theta, np.array(v.ranges_array())) for v in [began, *since]]
        prev = began
        for v in since:  # the view a target begins at belongs to the decision points before it
            rec.distance_m += math.hypot(v.pose.x - prev.pose.x, v.pose.y - prev.pose.y)
            rec.collisions += int(v.collided)
            r = v.ranges_array()
            self.views[v.step] = (v.pose.theta, np.array(r))
            self._travel.append((v.pose.x, v.pose.y, float(r.min()), v.step))
            prev = v
        rec.actions = current.step - began.step
        self._last = current
        self.final_pose = (round(current.pose.x, 6), round(current.pose.y, 6), round(current.pose.theta, 6))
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
        self._watch_progress(p, rec.actions, self.path)
        # every ENCLOSED_EVERY actions the advisors, who keep the sensed map, are asked first
        # whether the walls the robot has seen enclose the target
        enclosure = (0.8 * nav.reached_within_m if self.cfg.advisors.sensed_map
                     and rec.actions % ENCLOSED_EVERY == ENCLOSED_EVERY - 1 else 0.0)
        t0 = time.perf_counter()
        reply = self.advise(self._request(view, enclosure), view)
        if reply is not None and reply.ok and reply.enclosed:
            return self._end(view, False, "no way to the target: the walls the robot has seen enclose it")
        if reply is None or not reply.ok:
            self.missing_advice += 1
            why = reply.error if reply is not None else "no reply"
            decision = Decision(Action("pause", 0), 0, "fallback", f"no advice for this decision ({why}): pause")
        else:
            decision = self.arbiter.resolve(self.actions, rulings_of(reply), comments_of(reply, self.cfg),
                                            len(self.cfg.actions.rotate_rad) - 1, self._stages(view))
        self.decision_s.append(time.perf_counter() - t0)
        self.last_decision = decision
        self.last_credits = credits_of(decision, self.actions, reply)
        rec.actions += 1
        rec.tiers[decision.tier] = rec.tiers.get(decision.tier, 0) + 1
        for c in self.last_credits:
            rec.credits[c] = rec.credits.get(c, 0) + 1
        self.decisions_by_tier[decision.tier] = self.decisions_by_tier.get(decision.tier, 0) + 1
        return decision.action

    def _stages(self, view: View) -> tuple[frozenset[str], ...]:
        """The vote's stages (`Arbiter.resolve`): with `advisors.tier3_mode: alternate`, a heading
        (turns, or pause for no turn) then a move after a forward move or a pause, only a move
        after a turn (the authors' Controller, commented out there: rotate mode after a forward
        move or pause, linear mode after a turn); none otherwise."""
        if self.cfg.advisors.tier3_mode != "alternate":
            return ()
        move = frozenset({"forward", "pause"})
        return (frozenset({"left", "right", "pause"}), move) if heading_first(view.action) else (move,)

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
            self._trail.append((p.x, p.y, p.theta, self.views[view.step][1]))
            if self.sensed is not None:
                self.sensed.observe(view)
        self._last = view
        self.final_pose = (round(p.x, 6), round(p.y, 6), round(p.theta, 6))
        self._pass_waypoints(p)

    def _watch_progress(self, p, actions: int, path: list[tuple[float, float]]) -> None:
        """A stalled target, or a robot that has spun a full circle in place, changes strategy: the
        plan gets the way back along the robot's own trail in front of its remaining waypoints
        (`services.arbiter.stall`)."""
        nav = self.cfg.navigation
        if self.spin.observe(p.x, p.y, p.theta):
            # turned a full circle where it stands: back out along its own trail (the authors' GetOut)
            back = nav.retrace_m * 2.0 ** self.spin.spins
            self.spin.retraced()
            self._retrace(retrace_waypoints(np.asarray(path, dtype=np.float64), SPIN_AREA, back))
            return
        if not self.watch.observe(p.x, p.y, actions, self.next_waypoint):
            return
        back = nav.retrace_m * 2.0 ** self.watch.stalls
        way = retrace_waypoints(np.asarray(path, dtype=np.float64), nav.stall_decisions, back)
        self.watch.retraced(actions, 0)
        self._retrace(way)

    def _retrace(self, way: list[tuple[float, float]]) -> None:
        """The way back goes in front of the plan's remaining waypoints."""
        if not way:
            return
        rest = list(self.plan.waypoints[self.next_waypoint:]) if self.plan is not None else []
        if self.plan is not None:
            self.plan = dataclasses.replace(self.plan, waypoints=way + rest)
        else:
            self.plan = Plan(way, [], "retrace", "", 0.0, self.skeleton.version)
        self.next_waypoint = 0
        self._record.retraces += 1

    def _pass_waypoints(self, p) -> None:
        """Waypoints passed stay passed (Enforcer heads for the next unvisited one)."""
        if self.plan is not None:
            wps, within = self.plan.waypoints, self.cfg.advisors.waypoint_visited_m
            # a waypoint a little further on that the robot already stands at passes the ones before it
            ahead = range(self.next_waypoint, min(len(wps), self.next_waypoint + WAYPOINTS_AHEAD))
            at = [k for k in ahead if math.dist(wps[k], (p.x, p.y)) <= within]
            if at:
                self.next_waypoint = at[-1] + 1
            while self.next_waypoint < len(wps) and math.dist(wps[self.next_waypoint], (p.x, p.y)) <= within:
                self.next_waypoint += 1

    def _request(self, view: View, enclosure_m: float = 0.0) -> AdviseRequest:
        recent = self.path[-self.recent_positions:]
        return AdviseRequest(self.run_id, view.step, Point(*self._record.target), self._packed_waypoints(),
                             self.next_waypoint, self._record.actions, xy_bytes(recent), self._packed_regions(),
                             enclosure_m)

    def _packed_waypoints(self) -> bytes:
        """The plan's waypoints as a request carries them, packed once per plan: a plan is
        replaced, never changed in place, so the same plan object packs to the same bytes."""
        plan, packed = self._waypoints_packed
        if plan is not self.plan:
            packed = xy_bytes(self.plan.waypoints if self.plan else [])
            self._waypoints_packed = (self.plan, packed)
        return packed

    def _packed_regions(self) -> bytes:
        """The regions as (x, y, radius) float64 triples, packed once per list of regions (the
        list is replaced after each target, never changed in place)."""
        regions, packed = self._regions_packed
        if regions is not self.regions or len(regions) != len(self.regions):
            packed = np.array([[r.x, r.y, r.radius] for r in self.regions], dtype="<f8").reshape(-1, 3).tobytes()
            self._regions_packed = (self.regions, packed)
        return packed

    def _end(self, view: View, reached: bool, reason: str) -> None:
        rec = self._record
        rec.reached, rec.reason = reached, reason
        rec.time_s = view.sim_time_s - self._start_view.sim_time_s
        self.records.append(rec)
        self._record = None
        self.learn()
        return None
