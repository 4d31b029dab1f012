"""The one message contract: every message any service sends, in one module.

Each message is a small frozen dataclass with a `KIND` and a schema `VERSION`. `encode(msg)`
gives msgpack bytes (a map with `kind`, `v` and the fields); `decode(payload, cls)` checks
everything strictly and raises `MessageError` naming the field and the problem, so a receiver
can log, count and drop a bad payload instead of dying on it.

Units are SI and frames REP-103 (x forward, y left, angles counter-clockwise, radians). Laser
ranges travel as float32 bytes with LaserScan-style metadata, which is ~20x faster to encode
than a list of floats.
"""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import msgpack
import numpy as np

MAX_BEAMS = 100_000  # a sanity cap: no laser we simulate has more; refuses absurd arrays
MAX_ITEMS = 1_000_000  # the same for lists (regions, edges, cells)


class MessageError(ValueError):
    """A payload that does not decode to the expected message."""

    def __init__(self, kind: str, field_name: str, problem: str):
        self.kind = kind
        self.field = field_name
        self.problem = problem
        super().__init__(f"{kind}.{field_name}: {problem}" if field_name else f"{kind}: {problem}")


def _at_least(kind: str, name: str, value: int | float, low: int | float) -> None:
    if value < low:
        raise MessageError(kind, name, f"must be >= {low}, got {value}")


def _whole(kind: str, where: str, raw: bytes, size: int, what: str) -> None:
    """`raw` must hold whole items of `size` bytes (`what` names them in the error)."""
    if len(raw) % size:
        raise MessageError(kind, where, f"{len(raw)} bytes is not {what}")


def _finite(kind: str, where: str, raw: bytes, dtype: str) -> None:
    if raw and not np.isfinite(np.frombuffer(raw, dtype=dtype)).all():
        raise MessageError(kind, where, "contains NaN or infinite values")


def _pairs(kind: str, where: str, raw: bytes, what: str, items: str) -> None:
    """`raw` must hold at most MAX_ITEMS whole, finite float64 pairs."""
    _whole(kind, where, raw, 16, what)
    if len(raw) > 16 * MAX_ITEMS:
        raise MessageError(kind, where, f"{len(raw) // 16} {items} (at most {MAX_ITEMS})")
    _finite(kind, where, raw, "<f8")


ACTION_KINDS = ("forward", "left", "right", "pause")


@dataclass(frozen=True)
class Pose:
    x: float
    y: float
    theta: float


@dataclass(frozen=True)
class Action:
    """An action from the configured action set: a kind and an index into its sizes.

    `forward` sizes index `ActionConfig.forward_m`, `left`/`right` index `rotate_rad`
    (left = counter-clockwise), `pause` takes size 0.
    """

    KIND: ClassVar[str] = "action"
    VERSION: ClassVar[int] = 1
    kind: str
    size: int

    def __post_init__(self):
        if self.kind not in ACTION_KINDS:
            raise MessageError("action", "kind", f"expected one of {', '.join(ACTION_KINDS)}, got {self.kind!r}")
        if self.size < 0:
            raise MessageError("action", "size", f"must be >= 0, got {self.size}")

    def __str__(self) -> str:
        return "pause" if self.kind == "pause" else f"{self.kind}[{self.size}]"


@dataclass(frozen=True)
class View:
    """What the robot perceives after a step: its pose and one laser scan."""

    KIND: ClassVar[str] = "view"
    VERSION: ClassVar[int] = 1
    run_id: str
    step: int
    sim_time_s: float
    pose: Pose
    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: bytes  # float32 little-endian, one per beam, angle_min + i * angle_increment
    collided: bool = False  # the action that led here stopped at contact with a wall
    action: Action | None = None  # the action that led here; None after a reset

    @property
    def beams(self) -> int:
        return len(self.ranges) // 4

    def ranges_array(self) -> np.ndarray:
        """Read-only float32 view of the ranges (no copy)."""
        return np.frombuffer(self.ranges, dtype="<f4")

    def angles(self) -> np.ndarray:
        """Beam angles relative to the robot's heading, radians."""
        return self.angle_min + self.angle_increment * np.arange(self.beams)

    def check(self) -> None:
        _at_least(self.KIND, "step", self.step, 0)
        _at_least(self.KIND, "sim_time_s", self.sim_time_s, 0)
        if self.angle_increment <= 0:
            raise MessageError(self.KIND, "angle_increment", f"must be > 0, got {self.angle_increment}")
        if not 0 <= self.range_min < self.range_max:
            raise MessageError(self.KIND, "range_max", f"need 0 <= range_min < range_max, got "
                               f"{self.range_min}, {self.range_max}")
        _whole(self.KIND, "ranges", self.ranges, 4, "a whole number of float32")
        n = self.beams
        if n == 0 or n > MAX_BEAMS:
            raise MessageError(self.KIND, "ranges", f"{n} beams (expected 1..{MAX_BEAMS})")
        expected = round((self.angle_max - self.angle_min) / self.angle_increment) + 1
        if expected != n:
            raise MessageError(self.KIND, "ranges", f"{n} beams, but angle_min/angle_max/angle_increment "
                               f"describe {expected}")
        _finite(self.KIND, "ranges", self.ranges, "<f4")
        if (self.ranges_array() < 0).any():
            raise MessageError(self.KIND, "ranges", "contains negative ranges")


@dataclass(frozen=True)
class ResetRequest:
    """Start a new run: which world, where the robot starts, which seed drives the noise."""

    KIND: ClassVar[str] = "reset"
    VERSION: ClassVar[int] = 1
    run_id: str
    world: str = ""  # built-in name or path; empty keeps the node's current world
    start: Pose | None = None  # None: the world's own start pose
    seed: int = 0


@dataclass(frozen=True)
class ActRequest:
    """One lock-step action: answers the view numbered `step`, producing view `step + 1`."""

    KIND: ClassVar[str] = "act"
    VERSION: ClassVar[int] = 1
    run_id: str
    step: int
    action: Action

    def check(self) -> None:
        _at_least(self.KIND, "step", self.step, 0)


@dataclass(frozen=True)
class SimReply:
    """The simulator's answer to a reset or an act: the new view, or why it refused."""

    KIND: ClassVar[str] = "sim_reply"
    VERSION: ClassVar[int] = 1
    ok: bool
    error: str = ""
    view: View | None = None


@dataclass(frozen=True)
class NodeStats:
    """A node's counters, served on its `stats` key."""

    KIND: ClassVar[str] = "node_stats"
    VERSION: ClassVar[int] = 1
    node: str
    received: int
    served: int
    dropped: int  # payloads that did not decode
    refused: int  # decoded, but not acceptable (unknown action, stale step, ...)
    last_error: str = ""
    step: int = -1  # the newest step the node has taken in (-1: none yet); replay --lockstep waits on it


@dataclass(frozen=True)
class Seen:
    """The services whose liveliness tokens the simulator sees (`sim/seen`). A service declares
    its subscriptions before its token, on the same link, so a follower the simulator sees is
    sent every view published from then on: the explorer asks before view 0 instead of waiting
    a while and hoping."""

    KIND: ClassVar[str] = "seen"
    VERSION: ClassVar[int] = 1
    run_id: str
    services: list[str]


@dataclass(frozen=True)
class WorldInfo:
    """What the simulator tells a controller about its world: the name and the footprint only
    (the passage grid is laid over the footprint, III-B); never the walls."""

    KIND: ClassVar[str] = "world_info"
    VERSION: ClassVar[int] = 1
    name: str
    xmin: float
    ymin: float
    xmax: float
    ymax: float

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return (self.xmin, self.ymin, self.xmax, self.ymax)

    def check(self) -> None:
        if not (self.xmax > self.xmin and self.ymax > self.ymin):
            raise MessageError(self.KIND, "xmax", "empty footprint")


@dataclass(frozen=True)
class RegionMsg:
    """A skeleton region: a circle (metres), the passage that made it (0: learned in travel),
    and the view recorded at its centre (heading + float32 ranges, laid out as the update's
    `angle_min`/`angle_increment`), which the planner asks whether it detects a point."""

    x: float
    y: float
    radius: float
    passage: int = 0
    theta: float = 0.0
    ranges: bytes = b""
    step: int = -1  # the view number the region was built around (-1: unknown)


@dataclass(frozen=True)
class EdgeMsg:
    """A skeleton edge: regions a and b (indices), the shortest transition's length and endpoints,
    and the point halfway along that transition (None when the sender did not know it)."""

    a: int
    b: int
    distance: float
    ax: float
    ay: float
    bx: float
    by: float
    mx: float | None = None
    my: float | None = None


@dataclass(frozen=True)
class SkeletonUpdate:
    """A full, versioned snapshot of the skeleton. Versions only grow; `final` ends exploration."""

    KIND: ClassVar[str] = "skeleton"
    VERSION: ClassVar[int] = 1
    run_id: str
    version: int
    step: int
    sim_time_s: float
    regions: list[RegionMsg]
    edges: list[EdgeMsg]
    final: bool = False
    angle_min: float = 0.0
    angle_increment: float = 0.0
    range_max: float = 0.0

    def check(self) -> None:
        if self.version < 0 or self.step < 0:
            raise MessageError(self.KIND, "version", "version and step must be >= 0")
        n = len(self.regions)
        for k, e in enumerate(self.edges):
            if not (0 <= e.a < n and 0 <= e.b < n) or e.a == e.b:
                raise MessageError(self.KIND, f"edges[{k}]", f"joins regions {e.a} and {e.b} of {n}")
        for k, r in enumerate(self.regions):
            if r.radius <= 0:
                raise MessageError(self.KIND, f"regions[{k}].radius", f"must be > 0, got {r.radius}")
            where = f"regions[{k}].ranges"
            _whole(self.KIND, where, r.ranges, 4, "a float32 scan")
            if len(r.ranges) > 4 * MAX_BEAMS:
                raise MessageError(self.KIND, where, f"{len(r.ranges)} bytes is not a float32 scan")
            _finite(self.KIND, where, r.ranges, "<f4")


@dataclass(frozen=True)
class SkeletonRequest:
    """Ask for the newest skeleton snapshot (answered with a SkeletonUpdate)."""

    KIND: ClassVar[str] = "skeleton_request"
    VERSION: ClassVar[int] = 1
    run_id: str


@dataclass(frozen=True)
class Point:
    x: float
    y: float


@dataclass(frozen=True)
class PlanRequest:
    """Ask the planner for a plan from `start` to `target` on its newest skeleton. `start_legs`
    and `end_legs` (ours, `navigation.plan_ends: sensed`) are float64 (region, cost) pairs: the
    cost of the way between each end and the regions near it, through the robot's sensed map;
    with them the planner takes the ends that make the whole way cheapest. Empty (the default,
    and what version 1 sent): the paper's endpoint rules."""

    KIND: ClassVar[str] = "plan_request"
    VERSION: ClassVar[int] = 1
    run_id: str
    start: Point
    target: Point
    start_legs: bytes = b""
    end_legs: bytes = b""

    def check(self) -> None:
        _check_legs(self.KIND, self.start_legs, self.end_legs)

    def legs(self) -> tuple[dict[int, float], dict[int, float]]:
        """(start legs, end legs) as region -> cost."""
        return _legs_of(self.start_legs, self.end_legs)


def _check_legs(kind: str, start_legs: bytes, end_legs: bytes) -> None:
    for name, raw in (("start_legs", start_legs), ("end_legs", end_legs)):
        _pairs(kind, name, raw, "(region, cost) float64 pairs", "legs")
        legs = np.frombuffer(raw, dtype="<f8").reshape(-1, 2)
        if len(legs) and ((legs[:, 0] < 0).any() or (legs[:, 0] != np.floor(legs[:, 0])).any()
                          or (legs[:, 1] < 0).any()):
            raise MessageError(kind, name, "regions must be whole numbers >= 0 and costs >= 0")


def _legs_of(*raws: bytes) -> tuple[dict[int, float], ...]:
    return tuple({int(k): float(v) for k, v in np.frombuffer(raw, dtype="<f8").reshape(-1, 2).tolist()}
                 for raw in raws)


def legs_bytes(legs: dict[int, float] | None) -> bytes:
    """Region -> cost as the float64 (region, cost) pairs a `PlanRequest` carries."""
    return np.asarray(sorted((legs or {}).items()), dtype="<f8").reshape(-1, 2).tobytes()


@dataclass(frozen=True)
class LegsRequest:
    """The arbiter asks the advisors, who keep the robot's sensed map, for a plan's legs (ours,
    `navigation.plan_ends: sensed`) at the view of `step`: the cost of the way through the sensed
    map from `start` to each region centre (`centres`, float64 (x, y) pairs, the skeleton's
    regions in order), searched `margin_m` around it, and from each centre to within
    `target_within_m` of `target`; the robot stands within `start_within_m` of `start`."""

    KIND: ClassVar[str] = "legs_request"
    VERSION: ClassVar[int] = 1
    run_id: str
    step: int
    start: Point
    target: Point
    centres: bytes = b""
    start_within_m: float = 0.3
    target_within_m: float = 0.8
    margin_m: float = 15.0

    def check(self) -> None:
        _at_least(self.KIND, "step", self.step, 0)
        _pairs(self.KIND, "centres", self.centres, "(x, y) float64 pairs", "centres")
        for name in ("start_within_m", "target_within_m", "margin_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise MessageError(self.KIND, name, f"must be finite and > 0, got {value!r}")

    def centre_array(self) -> np.ndarray:
        return np.frombuffer(self.centres, dtype="<f8").reshape(-1, 2)


@dataclass(frozen=True)
class LegsReply:
    """A plan's legs (as `PlanRequest` carries them: float64 (region, cost) pairs, the regions a way
    reaches), or why there are none."""

    KIND: ClassVar[str] = "legs_reply"
    VERSION: ClassVar[int] = 1
    ok: bool
    step: int = 0
    start_legs: bytes = b""
    end_legs: bytes = b""
    error: str = ""

    def check(self) -> None:
        _check_legs(self.KIND, self.start_legs, self.end_legs)

    def legs(self) -> tuple[dict[int, float], dict[int, float]]:
        return _legs_of(self.start_legs, self.end_legs)


@dataclass(frozen=True)
class PlanReply:
    """A plan (waypoints, regions, which endpoint rule chose each end), or why there is none."""

    KIND: ClassVar[str] = "plan_reply"
    VERSION: ClassVar[int] = 1
    ok: bool
    error: str = ""
    skeleton_version: int = 0
    waypoints: list[Point] = dataclasses.field(default_factory=list)
    regions: list[int] = dataclasses.field(default_factory=list)
    start_rule: str = ""
    target_rule: str = ""
    cost_m: float = 0.0


@dataclass(frozen=True)
class AdviseRequest:
    """The arbiter asks the advisors about one decision: what it knows beyond the view of `step`
    (which the advisors receive on `sim/view`). `waypoints` (the plan, in order) and `recent`
    (the robot's last positions, oldest first) are float64 (x, y) pairs and `regions` float64
    (x, y, radius) triples: a plan has hundreds of waypoints, and packed arrays decode ~30x faster
    than a list of maps (version 2; version 1 sent lists of points). `enclosure_m` > 0 asks first
    whether the walls the robot has seen close every way from where it stands to within that
    distance of the target (the advisors own the sensed map; the reply's `enclosed`); 0, the
    default, asks nothing."""

    KIND: ClassVar[str] = "advise_request"
    VERSION: ClassVar[int] = 2
    run_id: str
    step: int
    target: Point
    waypoints: bytes = b""
    next_waypoint: int = 0
    step_in_task: int = 0
    recent: bytes = b""
    regions: bytes = b""
    enclosure_m: float = 0.0

    def check(self) -> None:
        if self.step < 0 or self.next_waypoint < 0 or self.step_in_task < 0:
            raise MessageError(self.KIND, "step", "step, next_waypoint and step_in_task must be >= 0")
        if not (math.isfinite(self.enclosure_m) and self.enclosure_m >= 0.0):
            raise MessageError(self.KIND, "enclosure_m", f"must be finite and >= 0, got {self.enclosure_m!r}")
        for name in ("waypoints", "recent"):
            _pairs(self.KIND, name, getattr(self, name), "(x, y) float64 pairs", "points")
        _whole(self.KIND, "regions", self.regions, 24, "(x, y, radius) float64 triples")
        _finite(self.KIND, "regions", self.regions, "<f8")

    def waypoint_list(self) -> list[tuple[float, float]]:
        """A plan's waypoints come again in every decision's request: the points of the bytes read
        last are kept (equal bytes, equal points; a fresh list each time, the caller's own)."""
        if self.waypoints != _WAYPOINTS_LAST[0]:
            _WAYPOINTS_LAST[:] = [self.waypoints, tuple(xy_list(self.waypoints))]
        return list(_WAYPOINTS_LAST[1])

    def recent_list(self) -> list[tuple[float, float]]:
        return xy_list(self.recent)


_WAYPOINTS_LAST: list = [b"", ()]  # the waypoint bytes read last, and their points


def xy_bytes(points) -> bytes:
    """(x, y) points as the float64 pairs a message carries (exact: the floats are the points')."""
    return np.asarray(points, dtype="<f8").reshape(-1, 2).tobytes()


def xy_list(raw: bytes) -> list[tuple[float, float]]:
    """Float64 (x, y) pairs back to a list of point tuples (the same floats)."""
    return [(x, y) for x, y in np.frombuffer(raw, dtype="<f8").reshape(-1, 2).tolist()]


@dataclass(frozen=True)
class RulingMsg:
    """One tier-1 advisor's ruling: an optional mandate, its vetoes, and why."""

    advisor: str
    mandate: Action | None = None
    vetoes: list[Action] = dataclasses.field(default_factory=list)
    reason: str = ""
    binding: bool = False  # the mandate stands against the earlier rulings' vetoes


@dataclass(frozen=True)
class CommentMsg:
    """One tier-3 advisor's comments: one float64 strength per action of the action set, in order."""

    advisor: str
    values: bytes = b""


@dataclass(frozen=True)
class AdviseReply:
    """The advisors' answer for one decision: every tier-1 ruling in order, every tier-3 comment.
    `enclosed`: the request asked (`enclosure_m`) and the seen walls enclose the target; such a
    reply carries no advice (the target is given up)."""

    KIND: ClassVar[str] = "advise_reply"
    VERSION: ClassVar[int] = 1
    ok: bool
    step: int = 0
    error: str = ""
    rulings: list[RulingMsg] = dataclasses.field(default_factory=list)
    comments: list[CommentMsg] = dataclasses.field(default_factory=list)
    enclosed: bool = False

    def check(self) -> None:
        for k, c in enumerate(self.comments):
            _whole(self.KIND, f"comments[{k}].values", c.values, 8, "float64s")
            _finite(self.KIND, f"comments[{k}].values", c.values, "<f8")


@dataclass(frozen=True)
class DecisionRecord:
    """What the arbiter decided at one step, and why (published for recording and figures)."""

    KIND: ClassVar[str] = "decision"
    VERSION: ClassVar[int] = 1
    run_id: str
    step: int
    target_index: int
    action: Action
    tier: int
    advisor: str
    reason: str


@dataclass(frozen=True)
class PlanRecord:
    """A plan the planner served: the request and its reply (published, so a recording holds
    the plans a run used and a replay can serve them again)."""

    KIND: ClassVar[str] = "plan_record"
    VERSION: ClassVar[int] = 1
    request: PlanRequest
    reply: PlanReply


@dataclass(frozen=True)
class HistoryRequest:
    """Views `first_step` .. `last_step` (inclusive; -1: the newest) of the simulator's episode,
    asked by a service that restarted and rebuilds its state from them."""

    KIND: ClassVar[str] = "history_request"
    VERSION: ClassVar[int] = 1
    run_id: str
    first_step: int = 0
    last_step: int = -1

    def check(self) -> None:
        _at_least(self.KIND, "first_step", self.first_step, 0)
        _at_least(self.KIND, "last_step", self.last_step, -1)


@dataclass(frozen=True)
class History:
    """A page of the episode's views, in step order; `newest` is the episode's newest step
    (-1 before any reset), so a client knows when it has them all."""

    KIND: ClassVar[str] = "history"
    VERSION: ClassVar[int] = 1
    run_id: str
    newest: int
    views: list[View] = dataclasses.field(default_factory=list)
    ok: bool = True
    error: str = ""
    episode: str = ""  # a fresh id at every reset: journals resume only the episode they were written in


@dataclass(frozen=True)
class ExitMsg:
    """Where a path left region `region` (a point on its circle) and the region it entered next
    (-1: none before the path ended). Regions index the skeleton of the update's
    `skeleton_version`."""

    x: float
    y: float
    region: int
    to: int = -1


@dataclass(frozen=True)
class DoorMsg:
    """Neighbouring exits of one region grouped: the arc's middle point, its length along the
    circle (metres) and its exits (indices into the update's `exits`)."""

    region: int
    x: float
    y: float
    width_m: float
    exits: list[int] = dataclasses.field(default_factory=list)


@dataclass(frozen=True)
class TrailMsg:
    """One target's path cleaned to markers that each see the next: the target, and the markers
    as float64 (x, y) pairs, first where the target began, last where it ended."""

    tx: float
    ty: float
    markers: bytes = b""


@dataclass(frozen=True)
class SpatialModelUpdate:
    """A full, versioned snapshot of the spatial model learned in travel beside the skeleton
    (`shared.spatial`): exits, doors, trails and the conveyor grid (`counts`: int32 cells, nx
    along x by ny along y, row-major, the cell (i, j) covering x0 + i * cell_m, y0 + j * cell_m).
    A version per finished target; versions only grow."""

    KIND: ClassVar[str] = "spatial_model"
    VERSION: ClassVar[int] = 1
    run_id: str
    version: int
    skeleton_version: int = 0
    exits: list[ExitMsg] = dataclasses.field(default_factory=list)
    doors: list[DoorMsg] = dataclasses.field(default_factory=list)
    trails: list[TrailMsg] = dataclasses.field(default_factory=list)
    x0: float = 0.0
    y0: float = 0.0
    cell_m: float = 2.0
    nx: int = 0
    ny: int = 0
    counts: bytes = b""

    def check(self) -> None:
        if self.version < 0 or self.skeleton_version < 0:
            raise MessageError(self.KIND, "version", "version and skeleton_version must be >= 0")
        for k, e in enumerate(self.exits):
            if e.region < 0 or e.to < -1:
                raise MessageError(self.KIND, f"exits[{k}]", f"region {e.region} to {e.to}: need region >= 0, to >= -1")
        for k, d in enumerate(self.doors):
            if d.region < 0 or d.width_m < 0 or not d.exits:
                raise MessageError(self.KIND, f"doors[{k}]", "needs a region >= 0, a width >= 0 and its exits")
            if any(not 0 <= i < len(self.exits) or self.exits[i].region != d.region for i in d.exits):
                raise MessageError(self.KIND, f"doors[{k}].exits", f"{d.exits} are not exits of region {d.region}")
        for k, t in enumerate(self.trails):
            if len(t.markers) % 16 or len(t.markers) > 16 * MAX_ITEMS:
                raise MessageError(self.KIND, f"trails[{k}].markers", f"{len(t.markers)} bytes is not (x, y) float64s")
            if t.markers and not np.isfinite(np.frombuffer(t.markers, dtype="<f8")).all():
                raise MessageError(self.KIND, f"trails[{k}].markers", "contains NaN or infinite values")
        if self.cell_m <= 0:
            raise MessageError(self.KIND, "cell_m", f"must be > 0, got {self.cell_m}")
        if self.nx < 0 or self.ny < 0 or self.nx * self.ny > MAX_ITEMS:
            raise MessageError(self.KIND, "nx", f"a grid of {self.nx} x {self.ny} cells (at most {MAX_ITEMS})")
        if len(self.counts) != 4 * self.nx * self.ny:
            raise MessageError(self.KIND, "counts", f"{len(self.counts)} bytes for {self.nx} x {self.ny} int32 cells")
        if self.counts and (np.frombuffer(self.counts, dtype="<i4") < 0).any():
            raise MessageError(self.KIND, "counts", "contains negative counts")


@dataclass(frozen=True)
class ModelReply:
    """The advisors' answer to a spatial model handed to them: taken (`ok`), the version now held."""

    KIND: ClassVar[str] = "model_reply"
    VERSION: ClassVar[int] = 1
    ok: bool
    version: int = -1
    error: str = ""


@dataclass(frozen=True)
class RunOrder:
    """One run of an experiment, sent to an experiment worker (a Dask task's only argument): the
    world and target list as the worker can open them (a built-in name or a path there), the
    config flags of the experiment (`--config`, `--set`, `--profile`), the seed and which
    navigator (SemaFORR-A when `ablation`); `png`: draw the run too (`experiment --png`)."""

    KIND: ClassVar[str] = "run_order"
    VERSION: ClassVar[int] = 2
    name: str
    world: str
    targets: str
    seed: int
    ablation: bool
    config_args: list[str] = dataclasses.field(default_factory=list)
    explore_minutes: float | None = None
    png: bool = False

    def check(self) -> None:
        for field_name in ("name", "world", "targets"):
            if not getattr(self, field_name):
                raise MessageError(self.KIND, field_name, "must not be empty")
        _at_least(self.KIND, "seed", self.seed, 0)
        if self.explore_minutes is not None and not self.explore_minutes > 0:
            raise MessageError(self.KIND, "explore_minutes", f"must be > 0, got {self.explore_minutes}")


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
RUN_KEYS = {"targets_reached": int, "targets_total": int, "per_target": list, "trajectory_sha256": str}


@dataclass(frozen=True)
class RunOutcome:
    """An experiment worker's answer to a `RunOrder` (a Dask task's result): the run's JSON as
    `semaforr run --json` writes it (`ok`), or why it failed; the worker's peak resident memory;
    the run's picture (PNG bytes) when the order asked for one."""

    KIND: ClassVar[str] = "run_outcome"
    VERSION: ClassVar[int] = 2
    name: str
    ok: bool
    result_json: str = ""
    error: str = ""
    peak_rss_mb: float = 0.0
    worker: str = ""
    png: bytes = b""

    def check(self) -> None:
        if not self.name:
            raise MessageError(self.KIND, "name", "must not be empty")
        if self.png and not self.png.startswith(PNG_SIGNATURE):
            raise MessageError(self.KIND, "png", f"not a PNG ({len(self.png)} bytes without its signature)")
        if not self.ok:
            return
        try:
            result = json.loads(self.result_json)
        except ValueError as exc:
            raise MessageError(self.KIND, "result_json", f"not JSON ({exc})") from None
        if not isinstance(result, dict):
            raise MessageError(self.KIND, "result_json", f"expected a map, got {type(result).__name__}")
        for key, tp in RUN_KEYS.items():
            if not isinstance(result.get(key), tp) or isinstance(result.get(key), bool):
                raise MessageError(self.KIND, f"result_json.{key}", f"expected {tp.__name__}, "
                                                                    f"got {type(result.get(key)).__name__}")

    def result(self) -> dict:
        return json.loads(self.result_json)


MESSAGES: dict[str, type] = {c.KIND: c for c in (Action, View, ResetRequest, ActRequest, SimReply, NodeStats, Seen,
                                                  SkeletonUpdate, SkeletonRequest, WorldInfo, PlanRequest,
                                                  PlanReply, AdviseRequest, AdviseReply, DecisionRecord,
                                                  PlanRecord, HistoryRequest, History,
                                                  SpatialModelUpdate, ModelReply, LegsRequest, LegsReply,
                                                  RunOrder, RunOutcome)}
M = TypeVar("M")


# -- codec ------------------------------------------------------------------------------------
#
# Each message type's encoder and decoder is built once from its type hints (a closure per field)
# and cached: walking `typing` and `dataclasses.fields` at every message cost more than the
# msgpack work itself. The checks and their wording are those of the field types below.


def _plain_of(tp: Any):
    """A function turning a value of type `tp` into msgpack's plain types (maps, lists, bytes),
    or None for a value that is plain already."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        (inner,) = [a for a in typing.get_args(tp) if a is not type(None)]
        conv = _plain_of(inner)
        return None if conv is None else (lambda v: None if v is None else conv(v))
    if origin is list:
        (item,) = typing.get_args(tp)
        conv = _plain_of(item)
        return _to_plain if conv is None else (lambda v: [conv(x) for x in v])
    if dataclasses.is_dataclass(tp):
        return lambda v: _encoder(tp)(v) if type(v) is tp else _to_plain(v)
    return None


_ENCODERS: dict[type, Any] = {}


def _encoder(cls: type):
    """`enc(msg) -> dict` for one message type, built once."""
    enc = _ENCODERS.get(cls)
    if enc is None:
        hints = _hints(cls)
        fields = [(f.name, _plain_of(hints[f.name])) for f in dataclasses.fields(cls)]

        def enc(value):  # the fields in their declared order
            return {name: getattr(value, name) if conv is None else conv(getattr(value, name))
                    for name, conv in fields}

        _ENCODERS[cls] = enc
    return enc


def _to_plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value):
        return _encoder(type(value))(value)
    if isinstance(value, (list, tuple)):
        return [_to_plain(v) for v in value]
    return value


def encode(msg: Any) -> bytes:
    body = _encoder(type(msg))(msg)
    body["kind"] = msg.KIND
    body["v"] = msg.VERSION
    return msgpack.packb(body, use_bin_type=True)


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _bool(kind: str, where: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise MessageError(kind, where, f"expected a bool, got {type(value).__name__}")
    return value


def _int(kind: str, where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise MessageError(kind, where, f"expected an integer, got {type(value).__name__}")
    return value


def _float(kind: str, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MessageError(kind, where, f"expected a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise MessageError(kind, where, f"expected a finite number, got {value!r}")
    return float(value)


def _str(kind: str, where: str, value: Any) -> str:
    if not isinstance(value, str):
        raise MessageError(kind, where, f"expected a string, got {type(value).__name__}")
    return value


def _bytes(kind: str, where: str, value: Any) -> bytes:
    if not isinstance(value, (bytes, bytearray)):
        raise MessageError(kind, where, f"expected bytes, got {type(value).__name__}")
    return bytes(value)


_SCALARS = {bool: _bool, int: _int, float: _float, str: _str, bytes: _bytes}


def _converter(tp: Any):
    """`conv(kind, where, value)`: the checked value of type `tp`, or MessageError."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        inner = _converter(args[0])
        return lambda kind, where, value: None if value is None else inner(kind, where, value)
    if tp in _SCALARS:
        return _SCALARS[tp]
    if origin is list:
        (item,) = typing.get_args(tp)
        conv = _converter(item)

        def as_list(kind: str, where: str, value: Any) -> list:
            if not isinstance(value, (list, tuple)):
                raise MessageError(kind, where, f"expected a list, got {type(value).__name__}")
            if len(value) > MAX_ITEMS:
                raise MessageError(kind, where, f"{len(value)} items (at most {MAX_ITEMS})")
            return [conv(kind, f"{where}[{k}]", v) for k, v in enumerate(value)]
        return as_list
    if dataclasses.is_dataclass(tp):
        return lambda kind, where, value: _build(tp, value, kind, where + ".")
    raise TypeError(f"unsupported field type {tp!r}")  # pragma: no cover


_PLANS: dict[type, tuple] = {}


def _plan(cls: type) -> tuple:
    """(field names, [(name, converter, required)]) of a message type, built once."""
    if cls not in _PLANS:
        hints = _hints(cls)
        fields = dataclasses.fields(cls)
        _PLANS[cls] = (frozenset(f.name for f in fields),
                       [(f.name, _converter(hints[f.name]),
                         f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)
                        for f in fields],
                       getattr(cls, "check", None))
    return _PLANS[cls]


def _convert(kind: str, where: str, tp: Any, value: Any) -> Any:
    return _converter(tp)(kind, where, value)


def _build(cls: type, body: Any, kind: str, prefix: str = "") -> Any:
    if not isinstance(body, dict):
        raise MessageError(kind, prefix.rstrip(".") or "", f"expected a map, got {type(body).__name__}")
    names, fields, check = _plan(cls)
    for key in body:
        if key not in names and not (prefix == "" and key in ("kind", "v")):
            raise MessageError(kind, f"{prefix}{key}", "unknown field")
    values = {}
    for name, conv, required in fields:
        if name not in body:
            if required:
                raise MessageError(kind, f"{prefix}{name}", "missing")
            continue
        values[name] = conv(kind, prefix + name, body[name])
    try:
        obj = cls(**values)
    except MessageError as exc:
        raise MessageError(kind, prefix + exc.field, exc.problem) from None
    if check is not None:
        try:
            obj.check()
        except MessageError as exc:
            raise MessageError(kind, prefix + exc.field, exc.problem) from None
    return obj


def decode(payload: bytes | bytearray | memoryview, cls: type[M]) -> M:
    """Decode and validate one message of type `cls`; raise MessageError on anything wrong."""
    kind = cls.KIND  # type: ignore[attr-defined]
    try:
        body = msgpack.unpackb(bytes(payload), raw=False, strict_map_key=True)
    except Exception as exc:  # msgpack raises several unrelated types for garbage
        raise MessageError(kind, "", f"not msgpack ({type(exc).__name__}: {exc})") from None
    if not isinstance(body, dict):
        raise MessageError(kind, "", f"expected a map, got {type(body).__name__}")
    if body.get("kind") != kind:
        raise MessageError(kind, "kind", f"expected {kind!r}, got {body.get('kind')!r}")
    if body.get("v") != cls.VERSION:  # type: ignore[attr-defined]
        raise MessageError(kind, "v", f"unsupported schema version {body.get('v')!r} "
                           f"(this build speaks {cls.VERSION})")  # type: ignore[attr-defined]
    return _build(cls, body, kind)
