"""Every parameter in one place, with the paper's defaults.

Sections of the paper are cited in each field's doc ("V: 660 beams"). A config loads from YAML
(`load_config(path)`), and any field can be overridden from the command line as
`--set section.field=value` (`apply_overrides`). Unknown keys and wrong types are refused with
a message naming the key.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml


def doc(text: str, **kw):
    """A config field with its documentation (and paper section) attached."""
    return field(metadata={"doc": text}, **kw)


@dataclass
class RobotConfig:
    body_width_m: float = doc("V: Freight's body is 0.8 m wide; simulated as a disc of this diameter", default=0.8)

    @property
    def radius_m(self) -> float:
        return self.body_width_m / 2


@dataclass
class LaserConfig:
    beams: int = doc("V: 660 distances per view", default=660)
    angle_increment_rad: float = doc("V: every 1/3 degree", default=math.radians(1.0 / 3.0))
    range_min_m: float = doc("LaserScan range_min; readings are never below it", default=0.0)
    range_max_m: float = doc("V: distances within 25 m; beams with no return report range_max", default=25.0)
    views_per_s: float = doc("V: fifteen views per second; the shortest action lasts one view period", default=15.0)
    range_noise_m: float = doc("std of Gaussian range noise (seeded); 0 = exact, as in the paper", default=0.0)

    @property
    def angle_min_rad(self) -> float:
        """Beams are centred on the heading: 660 beams x 1/3 degree span the paper's 220 degrees."""
        return -(self.beams - 1) / 2 * self.angle_increment_rad

    @property
    def angle_max_rad(self) -> float:
        return self.angle_min_rad + (self.beams - 1) * self.angle_increment_rad


@dataclass
class ActionConfig:
    forward_m: list[float] = doc("III-A: six forward lengths (authors' code: 0.1 to 3.2 m)",
                                 default_factory=lambda: [0.1, 0.2, 0.4, 0.8, 1.6, 3.2])
    rotate_rad: list[float] = doc("III-A: four rotation sizes each way; ours: 5, 15, 45 and 90 degrees",
                                  default_factory=lambda: [math.radians(d) for d in (5.0, 15.0, 45.0, 90.0)])


@dataclass
class SimConfig:
    linear_speed_m_s: float = doc("forward speed; the paper's tasks averaged ~0.8 m/s with turns included, "
                                  "so straight moves run at 1.0 m/s", default=1.0)
    angular_speed_rad_s: float = doc("rotation speed in place (90 degrees take ~1.6 s)", default=1.0)
    motion_noise: float = doc("std of forward-length noise as a fraction of the move (seeded); 0 = exact", default=0.0)
    turn_noise_rad: float = doc("std of heading noise per action, radians (seeded); 0 = exact", default=0.0)
    contact_gap_m: float = doc("a move that would collide stops this far short of contact", default=0.001)


@dataclass
class ExplorerConfig:
    move_m: float = doc("V: moves of 0.8 m during exploration, to match Freight's size", default=0.8)
    obstruction_margin_m: float = doc("V: Freight moves away from any obstruction within 0.15 m", default=0.15)
    stretch_min_m: float = doc("III-A / V: a stretch is at least d = 7 m long", default=7.0)
    orientation_window: int = doc("III-B / V: passage orientation averaged over the last 40 decision points",
                                  default=40)
    decisions_per_candidate: int = doc("V: at most 750 decisions per candidate", default=750)
    minutes: float = doc("V: exploration is limited to 20 minutes (simulated time)", default=20.0)
    # Table 1 sectors (the paper names them; the angles are ours, after the authors' code bundles)
    front_half_angle_rad: float = doc("Table 1: 'in front' = beams within +-45 degrees of the heading",
                                      default=math.radians(45.0))
    side_angle_rad: float = doc("Table 1: 'left' / 'right' sectors centred at +-90 degrees", default=math.pi / 2)
    side_half_angle_rad: float = doc("Table 1: half-width of the left/right sectors (41 beams in the authors' "
                                     "code)", default=math.radians(20.0 / 3.0))
    # III-A: stretches and candidates
    stretch_probe_step_rad: float = doc("III-A: stretches are sought along headings this far apart", 
                                        default=math.radians(2.0))
    stretch_offsets_m: list[float] = doc("III-A: stretches are also sought from points this far to either side of "
                                         "the robot (a narrow side hallway between two decision points)",
                                         default_factory=lambda: [0.2, 0.4])
    stretch_probe_margin_m: float = doc("III-A: a stretch must be free for the body plus this margin each side",
                                        default=0.05)
    front_factor: float = doc("III-A: a candidate goes to the front of the list when its average length "
                              "exceeds this many d (2d)", default=2.0)
    nearest_front: bool = doc("III-C (ours): among the candidates at the front of the list, take the one nearest "
                              "through the passage network first (the paper takes the top one)", default=True)
    link_stretches: bool = doc("III-A (ours): a stretch whose start and end lie on two different passages but "
                               "whose midpoint is unlabelled still qualifies (the paper allows one labelled point)",
                               default=True)
    longer_not_similar: bool = doc("III-A (ours): a stretch more than d longer than a similar one still "
                                   "qualifies (a hallway first glimpsed short is seen whole later)", default=True)
    similar_within_m: float = doc("III-A: two stretches are similar when within 1 m ...", default=1.0)
    similar_overlap: float = doc("III-A: ... with an Allen-relation overlap of at least 1/3 of their mean length",
                                 default=1.0 / 3.0)
    # III-B: pursuing a candidate
    end_within_m: float = doc("III-B: a passage ends within 0.5 m of its stretch's end", default=0.5)
    end_ahead_m: float = doc("III-B: ... or with only 0.1 m directly in front", default=0.1)
    hard_turn_rad: float = doc("III-B: a turn of more than 45 degrees off the passage's average orientation "
                               "ends it", default=math.radians(45.0))
    widening_factor: float = doc("III-B: a passage ends when length + max distance ahead < 1.5 x the average "
                                 "maximum width", default=1.5)
    widening_after: int = doc("III-B: the widening test starts after this many decision points of a passage "
                              "(a passage that begins at a junction sees both side hallways at once)", default=8)
    continuation_rad: float = doc("III-B: stretches within this angle of a passage's orientation continue it "
                                  "(the passage may curve or run past the laser's range)",
                                  default=math.radians(30.0))
    aim_tolerance_rad: float = doc("III-B: heading error tolerated before turning back toward the stretch",
                                   default=math.radians(8.0))
    # III-B: occupancy mapping and the passage grid
    cell_m: float = doc("III-B: passage grid cells are 1 m x 1 m", default=1.0)
    unobstructed_ratio: float = doc("III-B: a cell is unobstructed when hits / (hits + passes) <= 0.5",
                                    default=0.5)
    adjacent_m: float = doc("III-B: cells join the passage only within 2 m, immediately left or right", default=2.0)
    obstructed_within_m: float = doc("III-B: obstructed cells within 4 m are labelled obstructed", default=4.0)
    # III-C: travel between candidates
    near_start_m: float = doc("III-C: a candidate's start within 1 m is approached directly ...", default=1.0)
    start_within_m: float = doc("III-C: ... to within 0.5 m", default=0.5)
    waypoint_within_m: float = doc("III-C: a travel waypoint counts as reached within this distance",
                                   default=0.4)
    travel_move_m: float = doc("III-C: longest forward move when travelling along known passages (ours: "
                               "the path is known, so it need not creep at 0.8 m)", default=1.6)
    travel_decisions: int = doc("III-C: bound on decisions spent travelling to one candidate's start",
                                default=400)
    travel_patience: int = doc("III-C: travel gives up after this many steps without getting closer", default=40)
    last_attempts: int = doc("III-C: when the list empties, trips to the farthest labelled cell to look again",
                             default=1)
    # III-C: the skeleton
    region_min_radius_m: float = doc("III-C: smallest region kept (a circle around a decision point)",
                                     default=0.5)
    region_max_radius_m: float = doc("III-C: regions are capped at this radius", default=6.0)
    room_rules: str = doc("III-A: room classifier rules file ('' = the one shipped with the package)", default="")


@dataclass
class PlannerConfig:
    score_distance_weight: float = doc("IV: with no region containing or seeing a point, the region with the "
                                       "highest s = -5 x distance + degree is the plan's endpoint", default=5.0)
    grid_resolution_m: float = doc("IV (baseline): cell size of the metric-map A* on the true occupancy grid",
                                   default=0.2)


@dataclass
class AdvisorsConfig:
    tier1: list[str] = doc("IV / FORR tier 1, consulted in this order (the first surviving mandate decides)",
                           default_factory=lambda: ["Unwedge", "Victory", "AvoidObstacles", "NotOpposite",
                                                    "Enforcer", "FindAWay", "GetOut"])
    tier3: list[str] = doc("IV / FORR tier 3 voters (commonsense and model-based)",
                           default_factory=lambda: ["Greedy", "ElbowRoom", "BigStep", "Explorer", "GoAround",
                                                    "RegionLeaver", "Enter"])
    weights: list[float] = doc("weight of each tier-3 voter, in the order of tier3 (authors' code: all 1)",
                               default_factory=lambda: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    victory_within_m: float = doc("Victory: the target is 'in sight and reachable' within this distance",
                                  default=25.0)
    waypoint_visited_m: float = doc("Enforcer: a waypoint counts as visited within this distance", default=0.75)
    confined_decisions: int = doc("GetOut: confined when the last this-many positions stay within 1 m",
                                  default=10)
    replan_decisions: int = doc("FindAWay: recompute the route through the sensed map at least this often "
                                "(decisions)", default=40)
    sensed_cell_m: float = doc("FindAWay: cell size of the robot's own occupancy grid", default=0.1)
    sensed_clearance_m: float = doc("FindAWay: routes keep the body's centre this far from every hit cell",
                                    default=0.3)


@dataclass
class NavigationConfig:
    actions_per_target: int = doc("V: a target fails if not reached within 750 actions", default=750)
    reached_within_m: float = doc("a target counts as reached within this distance (authors' code: 1 m)",
                                  default=1.0)


@dataclass
class BusConfig:
    mode: str = doc("Zenoh session mode: 'peer' (embedded default, loopback) or 'client' (to a router, compose)",
                    default="peer")
    listen: list[str] = doc("endpoints this session listens on (peer mode)", default_factory=list)
    connect: list[str] = doc("endpoints this session connects to (the router in client mode)",
                             default_factory=list)
    multicast_scouting: bool = doc("off by default: multicast finds strangers on the LAN", default=False)
    request_timeout_s: float = doc("how long a lock-step request waits for its reply", default=10.0)
    connect_timeout_s: float = doc("how long a client keeps trying to reach its router", default=30.0)
    rejoin_timeout_s: float = doc("how long a service waits for a lost peer (its liveliness token gone) to come "
                                  "back before it gives up: a lost simulator ends the run with an error, lost "
                                  "advisors or planner mean deciding without them", default=30.0)
    security: str = doc("security YAML: usernames, passwords, TLS and the router's access control "
                        "(docs/SECURITY.md); needs mode client and bus.service; '' = none", default="")
    service: str = doc("the service this session authenticates as under bus.security (simulator, explorer, "
                       "planner, advisors, arbiter); '' = none", default="")


@dataclass
class LogConfig:
    rrd: str = doc("Rerun recording file written by default ('' = none)", default="")
    connect: str = doc("stream to a Rerun viewer at this URL instead, e.g. rerun+http://127.0.0.1:9876/proxy",
                       default="")
    scan_every: int = doc("log every n-th scan to Rerun (scans dominate the recording's size)", default=1)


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

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


class ConfigError(ValueError):
    pass


def _coerce(where: str, tp: Any, value: Any) -> Any:
    origin = typing.get_origin(tp)
    if origin is list:
        (item,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        return [_coerce(f"{where}[{k}]", item, v) for k, v in enumerate(value)]
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: expected true or false, got {value!r}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            return float(value)
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{where}: expected a string, got {value!r}")
    raise ConfigError(f"{where}: unsupported type {tp!r}")  # pragma: no cover


def _merge(obj: Any, data: dict, prefix: str) -> None:
    hints = typing.get_type_hints(type(obj))
    names = {f.name for f in dataclasses.fields(obj)}
    for key, value in data.items():
        where = f"{prefix}{key}"
        if key not in names:
            raise ConfigError(f"{where}: unknown setting (known: {', '.join(sorted(names))})")
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ConfigError(f"{where}: expected a mapping, got {value!r}")
            _merge(current, value, where + ".")
        else:
            setattr(obj, key, _coerce(where, hints[key], value))


def validate(cfg: Config) -> Config:
    checks = [
        (cfg.robot.body_width_m > 0, "robot.body_width_m must be > 0"),
        (cfg.laser.beams >= 1, "laser.beams must be >= 1"),
        (cfg.laser.angle_increment_rad > 0, "laser.angle_increment_rad must be > 0"),
        (cfg.laser.beams * cfg.laser.angle_increment_rad <= 2 * math.pi + 1e-9,
         "laser.beams x angle_increment_rad exceeds a full turn"),
        (0 <= cfg.laser.range_min_m < cfg.laser.range_max_m, "need 0 <= laser.range_min_m < laser.range_max_m"),
        (cfg.laser.views_per_s > 0, "laser.views_per_s must be > 0"),
        (len(cfg.actions.forward_m) >= 1 and all(v > 0 for v in cfg.actions.forward_m),
         "actions.forward_m must be a non-empty list of positive lengths"),
        (len(cfg.actions.rotate_rad) >= 1 and all(0 < v <= math.pi for v in cfg.actions.rotate_rad),
         "actions.rotate_rad must be a non-empty list of angles in (0, pi]"),
        (cfg.sim.linear_speed_m_s > 0 and cfg.sim.angular_speed_rad_s > 0, "sim speeds must be > 0"),
        (min(cfg.sim.motion_noise, cfg.sim.turn_noise_rad, cfg.laser.range_noise_m) >= 0, "noise must be >= 0"),
        (cfg.bus.mode in ("peer", "client", "router"), "bus.mode must be peer, client or router"),
        (cfg.bus.request_timeout_s > 0, "bus.request_timeout_s must be > 0"),
        (cfg.log.scan_every >= 1, "log.scan_every must be >= 1"),
        (len(cfg.advisors.weights) == len(cfg.advisors.tier3), "advisors.weights needs one weight per tier3 advisor"),
    ]
    for ok, message in checks:
        if not ok:
            raise ConfigError(message)
    return cfg


def from_dict(data: dict | None) -> Config:
    cfg = Config()
    if data:
        if not isinstance(data, dict):
            raise ConfigError(f"expected a mapping at the top level, got {type(data).__name__}")
        _merge(cfg, data, "")
    return validate(cfg)


def load_config(path: str | Path | None = None, overrides: list[str] | None = None) -> Config:
    data: dict = {}
    if path:
        try:
            with open(path, encoding="utf-8") as fh:
                data = yaml.safe_load(fh) or {}
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such config file") from None
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML: {exc}") from None
        try:
            cfg = from_dict(data)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}") from None
    else:
        cfg = Config()
    apply_overrides(cfg, overrides or [])
    return validate(cfg)


def apply_overrides(cfg: Config, overrides: list[str]) -> Config:
    """Apply `section.field=value` strings; the value is parsed as YAML (numbers, lists, bools)."""
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected section.field=value")
        key, raw = item.split("=", 1)
        parts = key.strip().split(".")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {item!r}: value is not valid YAML: {exc}") from None
        nested: Any = value
        for part in reversed(parts):
            nested = {part: nested}
        try:
            _merge(cfg, nested, "")
        except ConfigError as exc:
            raise ConfigError(f"--set {item!r}: {exc}") from None
    return validate(cfg)


def describe(cfg: Config | None = None) -> list[tuple[str, Any, str]]:
    """(key, value, doc) for every field: `semaforr config` prints this."""
    cfg = cfg or Config()
    rows = []
    for section in dataclasses.fields(cfg):
        sub = getattr(cfg, section.name)
        for f in dataclasses.fields(sub):
            rows.append((f"{section.name}.{f.name}", getattr(sub, f.name), f.metadata.get("doc", "")))
    return rows


def decision_digest(cfg: Config) -> str:
    """A digest of every parameter that shapes decisions (all but `bus` and `log`, which differ
    between the processes of one run): a journal resumes only under the config it was written
    under."""
    import hashlib
    import json
    from dataclasses import asdict

    body = {k: v for k, v in asdict(cfg).items() if k not in ("bus", "log")}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()[:16]
