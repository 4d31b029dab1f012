"""Every parameter in one place, with the paper's defaults.

Sections of the paper are cited in each field's doc ("V: 660 beams"). A config loads from YAML
(`load_config(path)`), and any field can be overridden from the command line as
`--set section.field=value` (`apply_overrides`) or from code (`override`). Every field
declares its type and what it allows next to it (`doc(text, default=..., ge=..., le=...,
choices=...)`, see `shared.params`), and `validate` checks every one of them, the advisors' own
parameters included, after a file loads and after every change. A refusal is a `ConfigError`
whose message is one line naming the field, e.g. `explorer.cell_m: must be > 0, got 0`.

The advisors the panel runs are entries, not parallel lists (IV: tier 1 in order, tier 3 with
weights)::

    advisors:
      tier1: [Unwedge, {name: Victory, params: {within_m: 25}}, ...]
      tier3: [{name: Greedy, weight: 1.0}, {name: Wall, class: my_pkg.wall:WallFollower}, ...]

An entry is an advisor's registered name, or a mapping: `name` (its id in rulings, comments
and `--set`), `class` (a registered advisor or an import path `module:Class`; default: the
name), `weight` (tier 3 only; default 1) and `params` (the advisor's own parameters). A mapping
in place of the list changes the entries it names and appends the others, so
`--set advisors.tier3.Greedy.weight=2` or
`--set advisors.tier1.FindAWay.params.replan_decisions=20` changes one entry: the keys are the
ones `semaforr config` prints.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .params import Allowed, ConfigError, coerce, doc, merge, rows, check_fields

__all__ = ["Config", "ConfigError", "AdvisorEntry", "doc", "load_config", "apply_overrides", "override",
           "NOISE_PRESETS", "noise_overrides",
           "validate", "describe", "settings", "decision_digest", "from_dict"]


@dataclass
class RobotConfig:
    body_width_m: float = doc("V: Freight's body is 0.8 m wide; simulated as a disc of this diameter", gt=0,
                              default=0.8)
    move_margin_m: float = doc("a forward move is chosen (and predicted) to end this far short of where the body "
                               "would touch a hit point of the view (the laser sees points, not surfaces)",
                               ge=0, default=0.05)

    # `semaforr robot`: driving a ROS 2 robot (services/robot/). The simulator ignores these.
    max_linear_speed_m_s: float = doc("semaforr robot: the fastest forward speed commanded on /cmd_vel, m/s",
                                      gt=0, default=0.5)
    max_angular_speed_rad_s: float = doc("semaforr robot: the fastest turn commanded on /cmd_vel, rad/s",
                                         gt=0, default=1.0)
    max_linear_accel_m_s2: float = doc("semaforr robot: forward acceleration and braking limit, m/s^2",
                                       gt=0, default=0.5)
    max_angular_accel_rad_s2: float = doc("semaforr robot: angular acceleration and braking limit, rad/s^2",
                                          gt=0, default=2.0)
    command_rate_hz: float = doc("semaforr robot: /cmd_vel is published this often while an action runs, and "
                                 "zero velocity as often while none does, Hz", gt=0, le=1000, default=20.0)
    position_tolerance_m: float = doc("semaforr robot: a forward move is done within this distance of its length "
                                      "(odometry), m", gt=0, default=0.02)
    heading_tolerance_rad: float = doc("semaforr robot: a rotation is done within this angle of its size "
                                       "(odometry), rad", gt=0, default=0.02)
    stop_margin_m: float = doc("semaforr robot: a forward move stops at once, cut short (the view says collided), "
                               "when the newest scan puts an obstruction this close ahead of the body's edge, m",
                               ge=0, default=0.03)
    scan_stale_s: float = doc("semaforr robot: a scan older than this (time since it arrived) is stale: motion "
                              "stops, and no view is made from it, s (15 Hz: under four periods)", gt=0, default=0.25)
    pose_stale_s: float = doc("semaforr robot: the same for the pose (/odom or /tf): the watchdog's heartbeat, s",
                              gt=0, default=0.25)
    pose_scan_skew_s: float = doc("semaforr robot: a view needs a pose and a scan stamped at most this far apart, s",
                                  gt=0, default=0.1)
    stale_wait_s: float = doc("semaforr robot: an action or reset waits this long for fresh data before it is "
                              "refused with a one-line error, s", ge=0, default=2.0)
    action_timeout_s: float = doc("semaforr robot: an action not done in this long is cut short (zero velocity, "
                                  "collided), s; with robot.stale_wait_s at most bus.request_timeout_s (the robot "
                                  "service checks), since a client gives up on its request then (3.2 m at 0.5 m/s "
                                  "and 0.5 m/s^2 take 7.4 s)", gt=0, default=8.0)

    @property
    def radius_m(self) -> float:
        return self.body_width_m / 2


@dataclass
class LaserConfig:
    beams: int = doc("V: 660 distances per view", ge=1, default=660)
    angle_increment_rad: float = doc("V: every 1/3 degree", gt=0, le=2 * math.pi, default=math.radians(1.0 / 3.0))
    range_min_m: float = doc("LaserScan range_min; readings are never below it", ge=0, default=0.0)
    range_max_m: float = doc("V: distances within 25 m; beams with no return report range_max", gt=0, default=25.0)
    views_per_s: float = doc("V: fifteen views per second; the shortest action lasts one view period",
                             gt=0, default=15.0)
    range_noise_m: float = doc("std of Gaussian range noise on every beam that returned, metres (seeded; 0 = exact, "
                               "as in the paper). Hokuyo UTM-30LX: +-30 mm to 10 m; SICK LMS111: +-30 mm "
                               "systematic, 12 mm statistical", ge=0, default=0.0)
    range_noise_per_m: float = doc("std of the range noise that grows with distance, metres per metre of range "
                                   "(added in quadrature to range_noise_m). Hokuyo URG-04LX: 3% of the distance "
                                   "beyond 1 m; UTM-30LX: +-50 mm at 10-30 m (about 0.2-0.5%)", ge=0, default=0.0)
    dropout_prob: float = doc("chance a beam that would have returned reports no return (range_max, as every "
                              "beam with no return does; dark or glossy surfaces, glass). Datasheets quote "
                              "detection ranges at 10% and 90% reflectivity, not a rate: 1% is an ordinary "
                              "indoor figure", ge=0, le=1, default=0.0)
    spurious_prob: float = doc("chance a beam reports a spurious short reading, uniform between range_min and its "
                               "true range (dust, mixed pixels at edges; no datasheet quotes it)", ge=0, le=1,
                               default=0.0)
    angle_jitter_rad: float = doc("std of each beam's bearing error, radians, capped at 0.45 of a beam step (the "
                                  "range is that of the jittered bearing, reported at the nominal one). Hokuyo "
                                  "UTM-30LX resolves 0.25 degrees (0.0044 rad); a quarter of that is 0.0011",
                                  ge=0, default=0.0)

    @property
    def angle_min_rad(self) -> float:
        """Beams are centred on the heading: 660 beams x 1/3 degree span the paper's 220 degrees."""
        return -(self.beams - 1) / 2 * self.angle_increment_rad


@dataclass
class ActionConfig:
    forward_m: list[float] = doc("III-A: six forward lengths (authors' code: 0.1 to 3.2 m)",
                                 gt=0, min_items=1, default_factory=lambda: [0.1, 0.2, 0.4, 0.8, 1.6, 3.2])
    rotate_rad: list[float] = doc("III-A: four rotation sizes each way; ours: 5, 15, 45 and 90 degrees",
                                  gt=0, le=math.pi, min_items=1,
                                  default_factory=lambda: [math.radians(d) for d in (5.0, 15.0, 45.0, 90.0)])


@dataclass
class SimConfig:
    linear_speed_m_s: float = doc("forward speed; the paper's tasks averaged ~0.8 m/s with turns included, "
                                  "so straight moves run at 1.0 m/s", gt=0, default=1.0)
    angular_speed_rad_s: float = doc("rotation speed in place (90 degrees take ~1.6 s)", gt=0, default=1.0)
    motion_noise: float = doc("std of forward-length noise as a fraction of the move (seeded); 0 = exact",
                              ge=0, default=0.0)
    turn_noise_rad: float = doc("std of heading noise per action, radians (seeded); 0 = exact", ge=0, default=0.0)
    contact_gap_m: float = doc("a move that would collide stops this far short of contact", ge=0, default=0.001)
    start: list[float] = doc("the robot's start pose [x, y] or [x, y, theta] (m, m, rad; world frame) instead of "
                             "the world's own; [] keeps the world's (the command-line flag --start X,Y[,THETA])",
                             ge=-1e6, le=1e6, default_factory=list)


@dataclass
class ExplorerConfig:
    move_m: float = doc("V: moves of 0.8 m during exploration, to match Freight's size", gt=0, default=0.8)
    obstruction_margin_m: float = doc("V: Freight moves away from any obstruction within 0.15 m", ge=0, default=0.15)
    stretch_min_m: float = doc("III-A / V: a stretch is at least d = 7 m long", gt=0, default=7.0)
    orientation_window: int = doc("III-B / V: passage orientation averaged over the last 40 decision points",
                                  ge=1, default=40)
    decisions_per_candidate: int = doc("V: at most 750 decisions per candidate", ge=1, default=750)
    minutes: float = doc("V: exploration is limited to 20 minutes (simulated time)", gt=0, default=20.0)
    # Table 1 sectors (the paper names them; the angles are ours, after the authors' code bundles)
    front_half_angle_rad: float = doc("Table 1: 'in front' = beams within +-45 degrees of the heading",
                                      gt=0, le=math.pi, default=math.radians(45.0))
    side_angle_rad: float = doc("Table 1: 'left' / 'right' sectors centred at +-90 degrees",
                                ge=0, le=math.pi, default=math.pi / 2)
    side_half_angle_rad: float = doc("Table 1: half-width of the left/right sectors (41 beams in the authors' "
                                     "code)", gt=0, le=math.pi, default=math.radians(20.0 / 3.0))
    # III-A: stretches and candidates
    stretch_probe_step_rad: float = doc("III-A: stretches are sought along headings this far apart", 
                                        gt=0, le=math.pi, default=math.radians(2.0))
    stretch_offsets_m: list[float] = doc("III-A: stretches are also sought from points this far to either side of "
                                         "the robot (a narrow side hallway between two decision points)",
                                         gt=0, default_factory=lambda: [0.2, 0.4])
    stretch_probe_margin_m: float = doc("III-A: a stretch must be free for the body plus this margin each side",
                                        ge=0, default=0.05)
    stretch_body_width_m: float = doc("III-A: the body a stretch must be free for (0: the robot's own, robot.body_width_m). "
                                      "The paper's HLC is set for Freight's 0.8 m body ('moves of 0.8 m to match "
                                      "Freight's size'); with a smaller simulated body, 0.8 keeps the stretches it "
                                      "sees those Freight would see, while the robot still moves as its own body",
                                      ge=0, default=0.0)
    front_factor: float = doc("III-A: a candidate goes to the front of the list when its average length "
                              "exceeds this many d (2d)", gt=0, default=2.0)
    nearest_front: bool = doc("III-C (ours): among the candidates at the front of the list, take the one nearest "
                              "through the passage network first (the paper takes the top one)", default=True)
    nearest_first: bool = doc("III-C (ours): take the candidate nearest through the passage network first, at the "
                              "front of the list or the back (less travel on GCWorld; on generated floors with "
                              "many rooms it enters rooms before hallways, so off)", default=False)
    link_stretches: bool = doc("III-A (ours): a stretch whose start and end lie on two different passages but "
                               "whose midpoint is unlabelled still qualifies (the paper allows one labelled point)",
                               default=True)
    longer_not_similar: bool = doc("III-A (ours): a stretch more than d longer than a similar one still "
                                   "qualifies (a hallway first glimpsed short is seen whole later)", default=True)
    open_floor_room_share: float = doc("III-A (ours): when more than this share of the views so far were rooms by "
                                       "the room classifier, the floor is open (halls around pillars, an atrium, "
                                       "open offices) and, once the list is empty, the stretches the room rule set "
                                       "aside become candidates; passages from them do not end by widening",
                                       ge=0, le=1, default=0.5)
    open_floor_after: int = doc("III-B (ours): decision points before a floor can be judged open for the widening "
                                "rule (a room seen from a hallway's first views is not an open floor)",
                                ge=0, default=100)
    open_floor_novelty: float = doc("III-C (ours): on an open floor a candidate is still worth exploring only when "
                                    "at least this share of the cells along its stretch (one a metre) belong to no "
                                    "passage yet: across open space many stretches end in the same corners, and "
                                    "each repeat costs a crossing of the floor (0: off)", ge=0, le=1, default=0.5)
    similar_within_m: float = doc("III-A: two stretches are similar when within 1 m ...", ge=0, default=1.0)
    similar_overlap: float = doc("III-A: ... with an Allen-relation overlap of at least 1/3 of their mean length",
                                 ge=0, le=1, default=1.0 / 3.0)
    # III-B: pursuing a candidate
    end_within_m: float = doc("III-B: a passage ends within 0.5 m of its stretch's end", gt=0, default=0.5)
    end_ahead_m: float = doc("III-B: ... or with only 0.1 m directly in front", ge=0, default=0.1)
    hard_turn_rad: float = doc("III-B: a turn of more than 45 degrees off the passage's average orientation "
                               "ends it", gt=0, le=math.pi, default=math.radians(45.0))
    widening_factor: float = doc("III-B: a passage ends when length + max distance ahead < 1.5 x the average "
                                 "maximum width", gt=0, default=1.5)
    widening_after: int = doc("III-B: the widening test starts after this many decision points of a passage "
                              "(a passage that begins at a junction sees both side hallways at once)", ge=0, default=8)
    continuation_rad: float = doc("III-B: stretches within this angle of a passage's orientation continue it "
                                  "(the passage may curve or run past the laser's range)",
                                  ge=0, le=math.pi, default=math.radians(30.0))
    aim_tolerance_rad: float = doc("III-B: heading error tolerated before turning back toward the stretch",
                                   ge=0, le=math.pi, default=math.radians(8.0))
    # III-B: occupancy mapping and the passage grid
    cell_m: float = doc("III-B: passage grid cells are 1 m x 1 m", gt=0, default=1.0)
    unobstructed_ratio: float = doc("III-B: a cell is unobstructed when hits / (hits + passes) <= 0.5",
                                    ge=0, le=1, default=0.5)
    adjacent_m: float = doc("III-B: cells join the passage only within 2 m, immediately left or right",
                            ge=0, default=2.0)
    obstructed_within_m: float = doc("III-B: obstructed cells within 4 m are labelled obstructed", ge=0, default=4.0)
    # III-C: travel between candidates
    near_start_m: float = doc("III-C: a candidate's start within 1 m is approached directly ...", ge=0, default=1.0)
    start_within_m: float = doc("III-C: ... to within 0.5 m", gt=0, default=0.5)
    waypoint_within_m: float = doc("III-C: a travel waypoint counts as reached within this distance",
                                   gt=0, default=0.4)
    travel_move_m: float = doc("III-C: longest forward move when travelling along known passages (ours: "
                               "the path is known, so it need not creep at 0.8 m)", gt=0, default=1.6)
    travel_decisions: int = doc("III-C: bound on decisions spent travelling to one candidate's start",
                                ge=1, default=400)
    travel_patience: int = doc("III-C: travel gives up after this many decisions (turns included) without getting "
                               "0.5 m closer", ge=1, default=60)
    blocked_start_m: float = doc("ours: a passage blocked (III-B: no clear step) before it has run this far was "
                                 "not explored: its stretch is forgotten, so the hallway can be listed from its "
                                 "other end (0 = off: it counts as explored, and hides that end)", ge=0, default=2.0)
    blocked_within_m: float = doc("ours: ... and no stretch that starts within this distance of where it began is "
                                  "listed again", ge=0, default=1.5)
    travel_setback_cells: float = doc("ours: when a trip along the passage network gives up, the network edges "
                                      "where it stopped (and those beside them, the same way) cost this many cells "
                                      "more, so later trips go round a gap the body could not pass (0 = off: BFS "
                                      "every time, as III-C says)", ge=0, default=25.0)
    travel_retries: int = doc("ours: a candidate whose start a trip did not reach, because the trip gave up "
                              "where the network is now charged, goes back on the end of the list this many "
                              "times (0 = set aside at once, as III-C does)", ge=0, default=1)
    travel_retrace: bool = doc("ours: a trip that starts off the passage network first retraces the robot's own "
                               "path back onto it (not to the nearest network cell, which may be behind a wall), "
                               "and a trip along the network that gave up does not then head straight for its "
                               "goal (that greedy approach is how the robot ends up in rooms)", default=True)
    travel_back_off: bool = doc("ours: a travel step after which the body did not move, with the view showing a "
                                "wall touching it, turns to the heading nearest the way on that leads away from "
                                "the contact and steps (a body pressed against a corner can move neither toward "
                                "it nor along the wall; under noise it meets one often)", default=True)
    touch_m: float = doc("ours: a beam end within the body's radius plus this is touching it", ge=0, default=0.05)
    back_off_m: float = doc("ours: how far a back-off steps (at most)", gt=0, default=0.4)
    last_attempts: int = doc("III-C: when the list empties, trips to the farthest labelled cell to look again",
                             ge=0, default=1)
    frontier_attempts: int = doc("III-C (ours): after the last attempts, trips to the edge of what the laser has "
                                 "seen (a cell a view found free beside one no view has entered: a side hallway "
                                 "glimpsed through a gap, which no stretch from where the robot stood reaches) "
                                 "to look round again; exploration ends after this many in a row list no candidate "
                                 "(0: the paper's end)", ge=0, default=0)
    frontier_order: str = doc("III-C (ours): which frontier a trip goes to first: the nearest, or the farthest "
                              "(as the paper's last attempt goes to the farthest labelled cell: to look from "
                              "somewhere else)", choices=("nearest", "farthest"), default="nearest")
    frontier_clear_m: float = doc("III-C (ours): a frontier trip's last leg runs straight where the view of the "
                                  "decision point it starts from shows this much room beside the body",
                                  ge=0, default=0.1)
    frontier_from_m: float = doc("III-C (ours): a frontier trip goes only where no decision point is this near "
                                 "(the robot has not looked round from there)", ge=0, default=1.5)
    # III-C: the skeleton
    region_min_radius_m: float = doc("III-C: smallest region kept (a circle around a decision point)",
                                     gt=0, default=0.5)
    region_max_radius_m: float = doc("III-C: regions are capped at this radius", gt=0, default=6.0)
    room_rules: str = doc("III-A: room classifier rules file ('' = the one shipped with the package)", default="")


@dataclass
class PlannerConfig:
    score_distance_weight: float = doc("IV: with no region containing or seeing a point, the region with the "
                                       "highest s = -5 x distance + degree is the plan's endpoint", ge=0, default=5.0)
    visible_within_m: float = doc("IV (the authors' code): a region's view sees a point only within this distance "
                                  "(their Controller: 20 m); 0: as far as the view's beams reach (the paper)",
                                  ge=0, default=0.0)
    region_visibility: str = doc("IV: which views tell whether a region sees a point (the 'visible' end): 'centre' "
                                 "(ours: the one view the region was built around, all three beams toward the "
                                 "point reaching past it) or 'views' (the authors' FORRRegion: every view taken "
                                 "inside the region folded into 360 one-degree bins of how far laser end points "
                                 "lie from its centre; seen when any of the five bins around the point's bearing "
                                 "reaches it; services/explorer/visibility.py)", choices=("centre", "views"),
                                 default="centre")
    score_from_edge: bool = doc("IV (the authors' code): the score's distance is from the region's edge "
                                "(distance - radius; their Controller uses -3 x that + degree) instead of its "
                                "centre (the paper)", default=False)
    grid_resolution_m: float = doc("IV (baseline): cell size of the metric-map A* on the true occupancy grid",
                                   gt=0, default=0.2)
    edge_midpoint: str = doc("IV: the waypoint between an edge's two endpoints is 'the midpoint on the path between "
                             "the regions': 'path' (halfway along the robot's own transition; the authors' "
                             "FORRRegionList::learnExits keeps that point) or 'straight' (ours: halfway along the "
                             "straight line between the endpoints, which may lie in a wall when the transition "
                             "bent). 'path' in the paper profile", choices=("straight", "path"), default="straight")


# IV: the default panel, in the authors' order; every tier-3 weight 1 as in their code
TIER1 = ["Unwedge", "Victory", "AvoidObstacles", "NotOpposite", "Enforcer", "FindAWay", "GetOut"]
TIER3 = ["Greedy", "ElbowRoom", "BigStep", "Explorer", "GoAround", "RegionLeaver", "Enter"]
ENTRY_KEYS = ("name", "class", "weight", "params")
WEIGHT = Allowed(lo=0)


@dataclass
class AdvisorEntry:
    """One advisor the panel runs: its id, the advisor class it runs, its weight (tier 3; None
    in tier 1) and its own parameters (an instance of the class's `Params`)."""

    name: str
    cls: str
    weight: float | None
    params: Any


def _advisor_class(spec: str, where: str):
    # the advisors declare their parameters with shared.params, so this import has no cycle
    from services.advisors.registry import advisor_class

    return advisor_class(spec, where)


def _update_entry(entry: AdvisorEntry, tier: int, change: Any, where: str) -> None:
    if not isinstance(change, dict):
        raise ConfigError(f"{where}: expected a mapping of class, weight and params, got {change!r}")
    for key in change:
        if key not in ENTRY_KEYS[1:]:
            raise ConfigError(f"{where}.{key}: unknown key of an advisor entry (known: {', '.join(ENTRY_KEYS)})")
    if "class" in change:
        entry.cls = coerce(f"{where}.class", str, change["class"])
    cls = _advisor_class(entry.cls, where)
    if cls.tier != tier:
        raise ConfigError(f"{where}: {entry.cls} is a tier-{cls.tier} advisor, not tier {tier}")
    if type(entry.params) is not cls.Params:
        entry.params = cls.Params()
    if "weight" in change:
        if tier == 1:
            raise ConfigError(f"{where}.weight: a tier-1 advisor has no weight (only tier-3 advisors vote)")
        entry.weight = coerce(f"{where}.weight", float, change["weight"])
    if "params" in change:
        merge(entry.params, change["params"], f"{where}.params.")


def _entry(tier: int, data: Any, where: str) -> AdvisorEntry:
    if isinstance(data, str):
        data = {"name": data}
    if not isinstance(data, dict) or not isinstance(data.get("name"), str) or not data["name"]:
        raise ConfigError(f"{where}: expected an advisor's name or a mapping with a name (and class, weight, "
                          f"params), got {data!r}")
    name = data["name"]
    entry = AdvisorEntry(name, name, 1.0 if tier == 3 else None, None)
    _update_entry(entry, tier, {k: v for k, v in data.items() if k != "name"}, f"{where.rsplit('[', 1)[0]}.{name}")
    return entry


def _entries(tier: int, current: list[AdvisorEntry], value: Any, where: str) -> list[AdvisorEntry]:
    """A list replaces the entries; a mapping {name: change} changes those named and appends the others."""
    if isinstance(value, list):
        return [_entry(tier, item, f"{where}[{k}]") for k, item in enumerate(value)]
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: expected a list of advisors (names or mappings with a name), got {value!r}")
    out = list(current)
    for name, change in value.items():
        entry = next((e for e in out if e.name == name), None)
        if entry is None:
            entry = AdvisorEntry(str(name), str(name), 1.0 if tier == 3 else None, None)
            out.append(entry)
        _update_entry(entry, tier, change, f"{where}.{name}")
    return out


def _tier_field(text: str, tier: int, names: list[str]):
    return field(default_factory=lambda: _entries(tier, [], list(names), f"advisors.tier{tier}"),
                 metadata={"doc": text, "allowed": Allowed(), "tier": tier})


@dataclass
class AdvisorsConfig:
    tier1: list[AdvisorEntry] = _tier_field("IV / FORR tier 1, consulted in this order (the first surviving "
                                            "mandate decides): advisor names or {name, class, params}", 1, TIER1)
    tier3: list[AdvisorEntry] = _tier_field("IV / FORR tier 3 voters (commonsense and model-based): advisor names "
                                            "or {name, class, weight, params}; weight 1 unless given (authors' "
                                            "code: all 1)", 3, TIER3)
    waypoint_visited_m: float = doc("Enforcer, FindAWay and the arbiter: a waypoint of the plan counts as visited "
                                    "within this distance", gt=0, default=0.75)
    voters_aim_at: str = doc("what the tier-3 voters take for the target while a plan has unvisited waypoints: "
                             "'target' (ours: the task's target) or 'waypoint' (the plan's next unvisited one, "
                             "the subgoal; the authors' code: Task::getX/getY answer the current waypoint "
                             "while a plan is active, and Greedy, Enter, RegionLeaver... read them)",
                             choices=("target", "waypoint"), default="target")
    steer: str = doc("how Victory, Enforcer and GetOut head for a point: 'nearest' (ours: the rotation nearest "
                     "the bearing once it is off by half the smallest one, then the longest unblocked move) or "
                     "'authors' (AgentState::moveTowards: the largest rotation short of the bearing once it is off "
                     "by more than the smallest one, so a turn never overshoots into a correction NotOpposite "
                     "forbids, then the longest move the vetoes so far leave standing, as their maxForwardAction "
                     "caps it)", choices=("nearest", "authors"), default="nearest")
    tier3_mode: str = doc("how tier 3 votes: 'ours' (every surviving action at once; a turn leaves the robot where "
                          "it stands, facing the new heading; each model-based voter's linear form judges the forward "
                          "moves and its rotation form the turns), 'authors' (their tier 3 as their code runs: "
                          "Tier3Advisor::allAdvice always sets inRotateMode, so only the rotation forms comment, each "
                          "on every action, at AgentState::getExpectedPositionAfterAction: a forward move's outcome, a "
                          "turn's point at the body's free run along its new heading up to the second-longest forward "
                          "move, 1.6 m; Greedy, RegionLeaver and Enter drop their facing terms and GoAround votes as "
                          "GoAroundRotation) or 'alternate' (as 'authors', with the alternation their Controller has "
                          "commented out: after a forward move or a pause the vote chooses a heading, among the turns "
                          "and no turn (while a forward move survives), judged at their look-ahead points; after a "
                          "turn, or when no turn wins, a move, among the forward moves (pause is left out: the "
                          "authors' move of 0 m let a turn-wait-turn-back cycle run; with no forward move left, "
                          "among every survivor)",
                          choices=("ours", "authors", "alternate"), default="ours")
    recent_positions: int = doc("each decision's request carries the robot's last this-many positions (Explorer's "
                                "memory), or more when an advisor looks further back (GetOut's "
                                "confined_decisions)", ge=1, default=30)
    sensed_map: bool = doc("ours: the robot keeps its own occupancy grid of what its laser has seen (FindAWay "
                           "routes through it; a target it shows walled off is given up early); the paper's "
                           "SemaFORR keeps no metric map", default=True)
    sensed_cell_m: float = doc("the panel's sensed map (the robot's own occupancy grid, FindAWay routes through "
                               "it): cell size", gt=0, default=0.1)
    sensed_clearance_m: float = doc("the sensed map's routes keep the body's centre this far from every cell "
                                    "believed occupied", ge=0, default=0.3)
    sensed_unknown_cost: float = doc("the sensed map's routes (FindAWay's ways, a plan's sensed ends): a step "
                                     "through a cell the laser has not seen costs this many times a seen one",
                                     ge=1, default=2.0)
    sensed_keep_marks_after: int = doc("ours: a spot of the sensed map the body failed this many times (marked too "
                                       "tight by FindAWay or Unwedge, each time after its last mark was forgotten) "
                                       "is kept when the marks are forgotten again (0: every mark is forgotten, as "
                                       "before). A spot the body passes clears its failures (sensed_unmark_passed); "
                                       "without that, 2 closed GCWorld doors the body passes at its third try and 3 "
                                       "was the default", ge=0, default=2)
    sensed_forget_at_new_target: str = doc("ours: which spots marked too tight during earlier targets a new target "
                                           "forgets (never those kept by sensed_keep_marks_after): 'none' (marks "
                                           "last until FindAWay's rules forget them), 'predicted' (the spots "
                                           "FindAWay marked because no move gained, as a doorway met at a bad angle "
                                           "gives; the spots where the body got wedged stay) or 'all'. 'predicted' "
                                           "and 'all' are faster on GCWorld, whose 0.836 m doors the body passes, "
                                           "and slower on Willow, whose 0.74-0.76 m doors it never passes (docs/"
                                           "RESULTS.md)", choices=("none", "predicted", "all"), default="none")
    sensed_unmark_passed: bool = doc("ours: a spot marked too tight that the body's centre has since crossed (one "
                                     "move from outside it, through it, out again) is unmarked and its failures "
                                     "cleared: the body fits there", default=True)
    enclosure_margin_m: float = doc("ours: every 50 actions a target is given up as walled off when the walls the "
                                    "robot has seen, each grown by the body's radius less this margin, leave no way "
                                    "to it (unseen cells count as open). The 0.8 m body: grown by 0.35 m, walls "
                                    "close a gap of at most six free 0.1 m cells (a door up to about 0.6 m wide), "
                                    "while a door the body passes (0.8 m) leaves eight or nine wherever its jambs "
                                    "fall in their cells; grown by 0.4 m they would close some", ge=0, default=0.05)
    sensed_occupied_ratio: float = doc("ours: a sensed cell is believed occupied once beams ended in it and their "
                                       "count is at least this share of its hits and passes (under range noise the "
                                       "free cell before a wall is hit by a few beams and crossed by many more)",
                                       gt=0, le=1, default=0.3)


@dataclass
class NavigationConfig:
    actions_per_target: int = doc("V: a target fails if not reached within 750 actions", ge=1, default=750)
    reached_within_m: float = doc("a target counts as reached within this distance (authors' code: 1 m)",
                                  gt=0, default=1.0)
    placeholder_first: bool = doc("the list's first entry is a placeholder, not a target: never travelled to, "
                                  "never counted. The authors' lists (target40test-N.conf, in every world of "
                                  "theirs) begin with `1 1`, the task their code explores under and ends when HLC "
                                  "ends (Controller::updateState, finishTask once highwayFinished == 1); V's task "
                                  "is the 40 targets after it. On in the paper profile", default=False)
    authors_placeholder: bool = doc("a list from a SemaFORR target file (target*.conf, by path or as a Menge world's "
                                    "list) whose first entry is exactly `1 1` begins with the authors' placeholder: "
                                    "left out, as their code and the paper's 40-target task leave it out (see "
                                    "placeholder_first). Other lists are kept whole; false travels to `1 1` as well",
                                    default=True)
    # the spatial model learned in travel (IV; the pieces are the authors' code's: services/arbiter/learning.py)
    door_gap_m: float = doc("doors: exits of one region no more than this far apart along its circle are one door "
                            "(ours: about the 0.8 m body of V plus a margin)", gt=0, default=1.0)
    trail_margin_m: float = doc("trails: a marker sees the next when every beam across the body's width (robot."
                                "radius_m either side of the line) reaches this far beyond it (ours: 0, the beam "
                                "just reaches)", ge=0, default=0.0)
    conveyor_cell_m: float = doc("conveyors: the grid over the footprint counting trail crossings (authors' code: "
                                 "2 m cells)", gt=0, default=2.0)
    conveyors_from_reached_only: bool = doc("conveyors count only the trails of targets that were reached (authors' "
                                            "code: Controller::learnSpatialModel populates the conveyor grid only "
                                            "when taskStatus, a target reached; trails, regions and exits learn "
                                            "from every target). Off: every trail, a 750-action wander included. "
                                            "On in the paper profile", default=False)
    travel_regions: str = doc("how a finished target's decision points become regions: 'grow' (ours: a point "
                              "outside every region adds its circle shrunk to the gap it leaves, so travel lays "
                              "chains of small tangent circles) or 'replace' (the authors' code, "
                              "FORRRegionList::learnRegionsAndExits: a circle of the point's clearance is dropped "
                              "when it overlaps a region at least as large, else it replaces the smaller ones it "
                              "overlaps; exploration's regions are kept). The paper's skeleton averaged 205 "
                              "vertices at the end of a task. 'replace' in the paper profile",
                              choices=("grow", "replace"), default="grow")
    merge_regions: bool = doc("IV, authors' code: once a target is done, regions that overlap are merged, each "
                              "group kept as its largest. Off by default: it changes the skeleton; our regions "
                              "never overlap (grow_regions shrinks each new one to its gap), so on, it merges "
                              "only regions within navigation.merge_within_m of each other", default=False)
    merge_within_m: float = doc("merged regions: circles closer than this count as overlapping (0: only true "
                                "overlaps, which grow_regions never makes)", ge=0, default=0.0)
    stall_decisions: int = doc("ours: a target is stalled after this many decisions without a new cell of "
                               "progress_cell_m or a waypoint passed; the robot then retraces its own trail out "
                               "(services/arbiter/stall.py). 0 = never", ge=0, default=40)
    progress_cell_m: float = doc("... the cells of that test", gt=0, default=1.0)
    spin_retrace_rad: float = doc("once the robot has turned this far where it stands (within 5 cm), it retraces "
                                  "its own trail out as a stalled one does (the authors' GetOut retraces after four "
                                  "quarter turns in place got it nowhere: 2 pi). 0 = never", ge=0, default=0.0)
    retrace_m: float = doc("a stalled robot walks back along its trail until this far beyond the stalled area "
                           "(twice as far at each further stall of the target)", gt=0, default=3.0)
    sensed_route: bool = doc("ours: when a target begins, the way through the robot's own sensed map (cells its "
                             "laser crossed, kept clear of what it hit) replaces the skeleton's plan if it is "
                             "shorter than the plan with its first and last legs; needs advisors.sensed_map "
                             "(services/arbiter/shortcut.py). Off: on GCWorld (5 + 5 runs, docs/RESULTS.md) it "
                             "replaced 2-5 plans of 40 and left SPL where it was (0.76)", default=False)
    sensed_route_spacing_m: float = doc("... the waypoints laid along that way, this far apart", gt=0, default=1.0)
    sensed_route_unseen_tail_m: float = doc("... that way may cross unseen cells only this near the target", ge=0,
                                            default=3.0)
    sensed_route_margin_m: float = doc("... and keeps the body's centre its radius plus this far from every cell the "
                                       "robot saw occupied", ge=0, default=0.05)
    plan_ends: str = doc("how a plan's two end regions are chosen: 'rules' (IV: the region containing the point, "
                         "else the nearest that sees it, else the best by distance and degree) or 'sensed' (ours: "
                         "whichever regions make the way through the robot's own sensed map between the point and "
                         "the region's centre, plus the way on the skeleton, cheapest; an end with no such region "
                         "within plan_ends_margin_m keeps the rule's; needs advisors.sensed_map). On GCWorld (25 + 25 runs, "
                         "docs/RESULTS.md) it raised SemaFORR's SPL from 0.77 to 0.82. 'rules' in the paper profile", choices=("rules", "sensed"), default="sensed")
    plan_ends_margin_m: float = doc("... the sensed-map ways to regions are looked for this far around each end",
                                    gt=0, default=15.0)


@dataclass
class BusConfig:
    mode: str = doc("Zenoh session mode: 'peer' (embedded default, loopback) or 'client' (to a router, compose)",
                    choices=("peer", "client", "router"), default="peer")
    listen: list[str] = doc("endpoints this session listens on (peer mode)", default_factory=list)
    connect: list[str] = doc("endpoints this session connects to (the router in client mode)",
                             default_factory=list)
    multicast_scouting: bool = doc("off by default: multicast finds strangers on the LAN", default=False)
    request_timeout_s: float = doc("how long a lock-step request waits for its reply", gt=0, default=10.0)
    connect_timeout_s: float = doc("how long a client keeps trying to reach its router", gt=0, default=30.0)
    rejoin_timeout_s: float = doc("how long a service waits for a lost peer (its liveliness token gone) to come "
                                  "back before it gives up: a lost simulator ends the run with an error, lost "
                                  "advisors or planner mean deciding without them", ge=0, default=30.0)
    security: str = doc("security YAML: usernames, passwords, TLS and the router's access control "
                        "(docs/SECURITY.md); needs mode client and bus.service; '' = none", default="")
    service: str = doc("the service this session authenticates as under bus.security (simulator, explorer, "
                       "planner, advisors, arbiter); '' = none", default="")


@dataclass
class LogConfig:
    rrd: str = doc("Rerun recording file written by default ('' = none)", default="")
    connect: str = doc("stream to a Rerun viewer at this URL instead, e.g. rerun+http://127.0.0.1:9876/proxy",
                       default="")
    scan_every: int = doc("log every n-th scan to Rerun (scans dominate the recording's size)", ge=1, default=1)
    batch_views: int = doc("views (steps) whose robot, scans, events, series and votes go to Rerun together, in "
                           "columns, each row at its own step and time: the recording is the same, writing it costs "
                           "~1/20th; a live viewer sees them up to this many steps late (1: each as it is logged)",
                           ge=1, le=100_000, default=100)


@dataclass
class Config:
    robot: RobotConfig = field(default_factory=RobotConfig)
    laser: LaserConfig = field(default_factory=LaserConfig)
    actions: ActionConfig = field(default_factory=ActionConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    explorer: ExplorerConfig = field(default_factory=ExplorerConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    advisors: AdvisorsConfig = field(default_factory=AdvisorsConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    bus: BusConfig = field(default_factory=BusConfig)
    log: LogConfig = field(default_factory=LogConfig)


# settings the advisors' entries took over, so that an old config file says where they went
MOVED = {"weights": "advisors.tier3.<name>.weight", "victory_within_m": "advisors.tier1.Victory.params.within_m",
         "confined_decisions": "advisors.tier1.GetOut.params.confined_decisions",
         "replan_decisions": "advisors.tier1.FindAWay.params.replan_decisions"}


def _special(obj: Any, key: str, current: Any, value: Any, where: str) -> bool:
    """The advisor lists are entries (see the module's doc), not plain fields."""
    if isinstance(obj, AdvisorsConfig) and key in MOVED:
        raise ConfigError(f"{where}: no longer a setting: each advisor entry has its own, now {MOVED[key]}")
    if isinstance(obj, AdvisorsConfig) and key in ("tier1", "tier3"):
        setattr(obj, key, _entries(int(key[-1]), current, value, where))
        return True
    return False


def _check(obj: Any, prefix: str) -> None:
    check_fields(obj, prefix)
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            _check(value, f"{prefix}{f.name}.")


def _check_advisors(a: AdvisorsConfig) -> None:
    seen: dict[str, str] = {}
    for tier, entries in ((1, a.tier1), (3, a.tier3)):
        for e in entries:
            where = f"advisors.tier{tier}.{e.name}"
            if e.name in seen:
                raise ConfigError(f"{where}: the name is listed twice ({seen[e.name]} too); give one entry another "
                                  "name (the same class may run under two names)")
            seen[e.name] = f"advisors.tier{tier}"
            cls = _advisor_class(e.cls, where)
            if cls.tier != tier:
                raise ConfigError(f"{where}: {e.cls} is a tier-{cls.tier} advisor, not tier {tier}")
            if type(e.params) is not cls.Params:
                raise ConfigError(f"{where}.params: expected {cls.__name__}.Params, got {type(e.params).__name__}")
            if tier == 3:
                if (why := WEIGHT.problem(e.weight)) is not None:
                    raise ConfigError(f"{where}.weight: {why}")
            elif e.weight is not None:
                raise ConfigError(f"{where}.weight: a tier-1 advisor has no weight (only tier-3 advisors vote)")
            _check(e.params, f"{where}.params.")


def validate(cfg: Config) -> Config:
    """Every field against what it allows (its type, range or choices), then what holds between
    fields; the first problem is raised as a one-line ConfigError."""
    _check(cfg, "")
    _check_advisors(cfg.advisors)
    if not cfg.advisors.sensed_map:
        for e in cfg.advisors.tier1 + cfg.advisors.tier3:
            if e.cls == "FindAWay":
                raise ConfigError(f"advisors.{'tier1' if e in cfg.advisors.tier1 else 'tier3'}.{e.name}: FindAWay "
                                  f"routes through the sensed map, and advisors.sensed_map is false")
    laser = cfg.laser
    checks = [
        (laser.beams * laser.angle_increment_rad <= 2 * math.pi + 1e-9,
         f"laser.beams x laser.angle_increment_rad: must be <= 2 pi (a full turn), got "
         f"{laser.beams} x {laser.angle_increment_rad:g}"),
        (laser.range_min_m < laser.range_max_m,
         f"laser.range_min_m: must be < laser.range_max_m ({laser.range_max_m:g}), got {laser.range_min_m:g}"),
        (len(cfg.sim.start) in (0, 2, 3) and all(math.isfinite(v) for v in cfg.sim.start),
         f"sim.start: expected [x, y] or [x, y, theta] (finite numbers), got {cfg.sim.start}"),
    ]
    for ok, message in checks:
        if not ok:
            raise ConfigError(message)
    return cfg


def from_dict(data: dict | None) -> Config:
    cfg = Config()
    if data:
        merge(cfg, data, "", _special)
    return validate(cfg)


# `--noise NAME`: one set of sensor and motion faults a user can name. Each field's doc gives the
# datasheet figure it mirrors (`semaforr config`); `realistic` is an ordinary indoor laser on a
# wheeled base: 3 cm range noise plus 0.5% of the distance, 1% dropouts, 0.1% spurious short
# readings, 0.001 rad bearing jitter, 5% forward-length noise and 0.03 rad heading noise per action.
NOISE_PRESETS: dict[str, dict[str, float]] = {
    "none": {},
    "realistic": {"laser.range_noise_m": 0.03, "laser.range_noise_per_m": 0.005, "laser.dropout_prob": 0.01,
                  "laser.spurious_prob": 0.001, "laser.angle_jitter_rad": 0.001,
                  "sim.motion_noise": 0.05, "sim.turn_noise_rad": 0.03},
}


def noise_overrides(name: str | None) -> list[str]:
    """The `--set` items of a noise preset (none for None); a ConfigError names the known ones."""
    if not name:
        return []
    if name not in NOISE_PRESETS:
        raise ConfigError(f"--noise {name!r}: not a noise preset (known: {', '.join(NOISE_PRESETS)})")
    return [f"{k}={v!r}" for k, v in NOISE_PRESETS[name].items()]


PROFILES_DIR = Path(__file__).resolve().parent / "profiles"


def profile_names() -> list[str]:
    """The shipped presets (`--profile NAME`): `paper` (the paper's SemaFORR) and `default` (ours)."""
    return sorted(p.stem for p in PROFILES_DIR.glob("*.yaml"))


def _read_yaml(path: str | Path, what: str):
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh) or {}
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: a directory, not a {what}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {_one_line(exc)}") from None
    return data


def load_config(path: str | Path | None = None, overrides: list[str] | None = None,
                profile: str | None = None) -> Config:
    """The defaults, then the `profile` preset (shared/profiles/NAME.yaml), then the YAML file at
    `path`, then each `section.field=value` override; validated after each layer."""
    cfg = Config()
    layers = []
    if profile:
        if profile not in profile_names():
            raise ConfigError(f"--profile {profile!r}: not a profile (known: {', '.join(profile_names())})")
        layers.append(PROFILES_DIR / f"{profile}.yaml")
    if path:
        layers.append(path)
    for layer in layers:
        data = _read_yaml(layer, "config file" if layer == path else "profile")
        try:
            merge(cfg, data, "", _special)
            validate(cfg)
        except ConfigError as exc:
            raise ConfigError(f"{layer}: {exc}") from None
    apply_overrides(cfg, overrides or [])
    return validate(cfg)


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def _set(cfg: Config, key: str, value: Any) -> None:
    nested: Any = value
    for part in reversed(key.strip().split(".")):
        if not part:
            raise ConfigError(f"{key!r}: expected section.field")
        nested = {part: nested}
    merge(cfg, nested, "", _special)


def _commit(cfg: Config, change: typing.Callable[[Config], None]) -> Config:
    """Make `change` on a copy, validate it, and only then take it into `cfg`: a refused change
    leaves `cfg` as it was."""
    trial = copy.deepcopy(cfg)
    change(trial)
    validate(trial)
    for f in dataclasses.fields(cfg):
        setattr(cfg, f.name, getattr(trial, f.name))
    return cfg


def apply_overrides(cfg: Config, overrides: list[str]) -> Config:
    """Apply `section.field=value` strings; the value is parsed as YAML (numbers, lists, bools).
    All or none: `cfg` is changed only when the result is valid."""
    def change(trial: Config) -> None:
        for item in overrides:
            if "=" not in item:
                raise ConfigError(f"--set {item!r}: expected section.field=value")
            key, raw = item.split("=", 1)
            try:
                value = yaml.safe_load(raw)
            except yaml.YAMLError as exc:
                raise ConfigError(f"--set {item!r}: value is not valid YAML: {_one_line(exc)}") from None
            try:
                _set(trial, key, value)
            except ConfigError as exc:
                raise ConfigError(f"--set {item!r}: {exc}") from None

    return _commit(cfg, change)


def override(cfg: Config, key: str, value: Any, flag: str = "") -> Config:
    """Change one setting from code (a command-line flag such as --minutes) the way `--set` does:
    merged by its dotted key and validated; `cfg` is left as it was when the value is refused.
    `flag` names the flag in the error."""
    try:
        return _commit(cfg, lambda trial: _set(trial, key, value))
    except ConfigError as exc:
        raise ConfigError(f"{flag} {value!r}: {exc}" if flag else str(exc)) from None


def settings(cfg: Config | None = None) -> list[tuple[str, Any, str, Allowed, Any]]:
    """(key, value, doc, allowed, type) for every setting, the advisors' entries and parameters
    included, keyed the way `--set` takes them."""
    cfg = cfg or Config()
    out = []
    for section in dataclasses.fields(cfg):
        sub = getattr(cfg, section.name)
        hints = typing.get_type_hints(type(sub))
        for f in dataclasses.fields(sub):
            key, value = f"{section.name}.{f.name}", getattr(sub, f.name)
            if "tier" in f.metadata:
                out.append((key, [e.name for e in value], f.metadata["doc"], f.metadata["allowed"], hints[f.name]))
                for e in value:
                    out += _entry_settings(f"{key}.{e.name}", e)
            else:
                out.append((key, value, f.metadata.get("doc", ""), f.metadata.get("allowed", Allowed()),
                            hints[f.name]))
    return out


def _entry_settings(key: str, e: AdvisorEntry) -> list:
    out = [(f"{key}.class", e.cls, "the advisor this entry runs: a registered name or an import path module:Class",
            Allowed(), str)]
    if e.weight is not None:
        out.append((f"{key}.weight", e.weight, "the weight of this advisor's vote", WEIGHT, float))
    for k, value, f in rows(e.params, f"{key}.params."):
        owner = _owner_of(e.params, k[len(key) + len(".params."):])
        out.append((k, value, f.metadata.get("doc", ""), f.metadata.get("allowed", Allowed()),
                    typing.get_type_hints(owner)[f.name]))
    return out


def _owner_of(params: Any, dotted: str) -> type:
    obj = params
    for part in dotted.split(".")[:-1]:
        obj = getattr(obj, part)
    return type(obj)


def describe(cfg: Config | None = None) -> list[tuple[str, Any, str]]:
    """(key, value, doc) for every setting: `semaforr config` prints this."""
    return [(key, value, text) for key, value, text, _, _ in settings(cfg)]


def decision_digest(cfg: Config) -> str:
    """A digest of every parameter that shapes decisions (all but `bus` and `log`, which differ
    between the processes of one run): a journal resumes only under the config it was written
    under."""
    body = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in ("bus", "log")}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()[:16]
