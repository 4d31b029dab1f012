"""Rerun logging: one entity-path layout and two timelines for every service.

Layout (all in metres, world frame, y up):

| entity path            | archetype      | what                                  |
|------------------------|----------------|---------------------------------------|
| `world/walls`          | LineStrips2D   | the walls (static)                    |
| `world/targets/<list>` | Points2D       | a world's target lists (static)       |
| `world/robot`          | Points2D       | the robot's disc (radius = body)      |
| `world/robot/marker`   | Points2D       | an outlined dot of fixed screen size on it (seen at any zoom) |
| `world/robot/heading`  | Arrows2D       | its heading                           |
| `world/robot/trail`    | LineStrips2D   | the path so far                       |
| `world/robot/scan`     | Points2D       | laser hits (beams that hit a wall)    |
| `sim/events`           | TextLog        | resets, refusals, collisions          |
| `model/passages`       | Boxes2D        | passage grid cells, coloured by passage |
| `model/obstructed`     | Boxes2D        | obstructed passage-grid cells          |
| `model/candidate`      | LineStrips2D   | the stretch being pursued              |
| `model/candidates`     | LineStrips2D   | the candidate list's stretches         |
| `model/regions`        | Points2D       | skeleton regions (disc radius = region) |
| `model/edges`          | LineStrips2D   | skeleton edges through their endpoints |
| `model/exits`          | Points2D       | exits learned in travel (on region circles) |
| `model/doors`          | Points2D       | doors: grouped exits (radius = half the arc) |
| `model/trails`         | LineStrips2D   | each target's trail through its markers |
| `model/conveyors`      | Boxes2D        | conveyor cells crossed by trails (alpha = count) |
| `model/ended`          | Points2D       | where exploration ended: the model/ above is what it left |
| `explorer/events`      | TextLog        | passages begun and ended, travel       |
| `plan/waypoints`       | LineStrips2D   | the current target's plan (waypoints)  |
| `plan/target`          | Points2D       | the current target                     |
| `arbiter/votes/<action>` | BarChart     | tier 3: each surviving action's total, one bar per action (`forward_0.8m`, `left_45deg`, ...) |
| `arbiter/events`       | TextLog        | each decision: tier, advisor, reason   |
| `metrics/coverage`     | Scalars        | coverage of the skeleton: each version exploration publishes, then at each target (arbiter) |
| `metrics/decision_ms`  | Scalars        | wall time of each decision (advice + arbitration) |
| `metrics/distance_m`   | Scalars        | distance travelled so far               |

Timelines: `step` (sequence: the view number) and `sim_time` (duration, seconds).

The map is drawn y-up as the world is (Rerun's 2-D view is y-down: `world`, `model` and `plan`
each carry a static y-flip), floor layers (passage grid, regions, candidates) faint and behind,
the robot last in a colour nothing else uses. Lines and scan points have a fixed screen width
(negative radii are UI points), so they read at any zoom. Every recording that draws the walls
carries a default blueprint (`blueprint`): the map at the world's extent, the three time
series, the explorer's and the arbiter's logs apart, the votes.
A recording goes to an `.rrd` file by default; `connect` streams to a viewer instead (or as
well, when both are given).
Several processes may log to one recording by sharing its recording id (the run id).
"""

from __future__ import annotations

import importlib
import threading

import numpy as np


class _Rerun:
    """rerun-sdk, imported at its first use (~0.3 s of a service's start): a process that
    records nothing (a bench, an experiment's worker, a service without --rrd) never pays it."""

    def __getattr__(self, name: str):
        module = importlib.import_module("rerun")
        globals()["rr"] = module
        return getattr(module, name)


rr = _Rerun()

APP_ID = "semaforr"

WALLS = "world/walls"
TARGETS = "world/targets"
ROBOT = "world/robot"
HEADING = "world/robot/heading"
TRAIL = "world/robot/trail"
SCAN = "world/robot/scan"
SIM_EVENTS = "sim/events"
PASSAGES = "model/passages"
OBSTRUCTED = "model/obstructed"
CANDIDATE = "model/candidate"
CANDIDATES = "model/candidates"
REGIONS = "model/regions"
EDGES = "model/edges"
EXITS = "model/exits"
DOORS = "model/doors"
TRAILS = "model/trails"
CONVEYORS = "model/conveyors"
EXPLORER_EVENTS = "explorer/events"
PLAN = "plan/waypoints"
TARGET = "plan/target"
VOTES = "arbiter/votes"
ARBITER_EVENTS = "arbiter/events"
ROBOT_MARKER = "world/robot/marker"
ENDED = "model/ended"
COVERAGE = "metrics/coverage"
DECISION_MS = "metrics/decision_ms"
DISTANCE = "metrics/distance_m"
MAP_ROOTS = ("world", "model", "plan")  # what the map view draws, each flipped y-up

WALL_COLOR = (60, 60, 70)
ROBOT_COLOR = (0, 205, 215)  # cyan: no other layer uses it
SCAN_COLOR = (220, 30, 60)
TRAIL_COLOR = (70, 90, 200, 170)
EDGE_COLOR = (230, 120, 0)
# Points are drawn opaque (an alpha only darkens them), so the floor's discs get pale colours
REGION_COLOR = (212, 236, 210)
PLAN_COLOR = (200, 0, 200)

# Draw order, back to front: the floor's layers, walls, the model's lines, the plan, the robot.
ORDER = {"regions": -40.0, "passages": -30.0, "obstructed": -29.0, "conveyors": -28.0, "candidates": -20.0,
         "walls": 0.0, "edges": 5.0, "trails": 6.0, "doors": 7.0, "exits": 8.0, "trail": 9.0, "plan": 10.0,
         "target": 11.0, "scan": 20.0, "ended": 30.0, "robot": 100.0, "heading": 101.0, "marker": 102.0}


def ui(points: float) -> float:
    """A radius in screen points (Rerun takes negative radii so), the same at any zoom."""
    return -abs(points)


def action_name(kind: str, size: int, forward_m, rotate_rad) -> str:
    """An action as a bar's name: `forward_0.8m`, `left_45deg`, `pause`."""
    import math

    if kind == "forward":
        return f"forward_{forward_m[size]:g}m"
    if kind in ("left", "right"):
        return f"{kind}_{math.degrees(rotate_rad[size]):.0f}deg"
    return kind


def blueprint(bounds: tuple[float, float, float, float]):
    """The default layout: the map at the world's extent (y-up), the time series, the explorer's
    and the arbiter's logs side by side, the votes."""
    import rerun.blueprint as rrb
    from rerun.blueprint.components import TextLogColumn

    x0, y0, x1, y1 = (float(v) for v in bounds)
    m = 0.02 * max(x1 - x0, y1 - y0)
    # the view's y is the world's -y (the flip on each map root)
    bounds2d = rrb.VisualBounds2D(x_range=[x0 - m, x1 + m], y_range=[-(y1 + m), -(y0 - m)])
    the_map = rrb.Spatial2DView(name="map (y up, metres)", origin="/",
                                contents=[f"+ /{r}/**" for r in MAP_ROOTS], visual_bounds=bounds2d,
                                background=(248, 248, 245))
    whole = rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                                                  end=rrb.TimeRangeBoundary.infinite()))  # the whole run
    series = rrb.Vertical(
        rrb.TimeSeriesView(name="coverage of the skeleton", origin=f"/{COVERAGE}", axis_x=whole),
        rrb.TimeSeriesView(name="decision time (ms)", origin=f"/{DECISION_MS}", axis_x=whole),
        rrb.TimeSeriesView(name="distance travelled (m)", origin=f"/{DISTANCE}", axis_x=whole),
        rrb.BarChartView(name="tier-3 votes by action", origin=f"/{VOTES}"))
    logs = rrb.Horizontal(
        rrb.TextLogView(name="explorer and simulator events", origin="/", contents=["+ /explorer/events",
                                                                                  "+ /sim/events"]),
        rrb.TextLogView(name="arbiter decisions", origin=f"/{ARBITER_EVENTS}",
                        columns=rrb.TextLogColumns(text_log_columns=[TextLogColumn("EntityPath", visible=False),
                                                                     TextLogColumn("LogLevel", visible=False),
                                                                     TextLogColumn("Body")])))
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(the_map, logs, row_shares=[3, 1]), series,
                                        column_shares=[5, 2]),
                         rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(state="collapsed"))


class _Batches:
    """What a `Recording` holds back to send in columns (`rr.send_columns`): per entity, one row
    per logged time, each row's step and simulated time with it. One `rr.log` of a small
    archetype costs ~0.5 ms of Python (a bar chart ~0.9 ms); a column of a hundred rows costs
    about what one row did, so the robot, its scans, the events, the series and the votes are
    written in batches, each row at its own step and time: the recording holds exactly what
    logging each would have."""

    def __init__(self):
        self.rows: dict[str, tuple[str, list]] = {}  # entity -> (kind, [(step, sim time, payload)])

    def add(self, entity: str, kind: str, step: int, sim_time_s: float, payload) -> None:
        self.rows.setdefault(entity, (kind, []))[1].append((step, sim_time_s, payload))

    def send(self, rec) -> None:
        rows, self.rows = self.rows, {}
        for entity, (kind, got) in rows.items():
            steps = np.array([r[0] for r in got], dtype=np.int64)
            times = np.array([r[1] for r in got], dtype=np.float64)
            indexes = [rr.TimeColumn("step", sequence=steps), rr.TimeColumn("sim_time", duration=times)]
            rec.send_columns(entity, indexes=indexes, columns=_COLUMNS[kind]([r[2] for r in got]))


def _robot_columns(rows: list) -> list:
    n = len(rows)
    xy = np.array([(x, y) for x, y, _, _ in rows], dtype=np.float32).reshape(-1, 2)
    radii = np.array([r for *_, r in rows], dtype=np.float32)
    return list(rr.Points2D.columns(positions=xy, radii=radii, colors=np.tile(_rgba(ROBOT_COLOR), (n, 1)),
                                    draw_order=np.full(n, ORDER["robot"], np.float32)))


def _marker_columns(rows: list) -> list:
    n = len(rows)
    xy = np.repeat(np.array([(x, y) for x, y, _, _ in rows], dtype=np.float32).reshape(-1, 2), 2, axis=0)
    pairs = list(rr.Points2D.columns(positions=xy, radii=np.tile(np.array([ui(7), ui(4.5)], np.float32), n),
                                     colors=np.tile(np.stack([_rgba((0, 0, 0)), _rgba(ROBOT_COLOR)]), (n, 1)))
                 .partition(np.full(n, 2)))
    return pairs + list(rr.Points2D.columns(draw_order=np.full(n, ORDER["marker"], np.float32)))


def _heading_columns(rows: list) -> list:
    n = len(rows)
    origins = np.array([(x, y) for x, y, _, _ in rows], dtype=np.float64).reshape(-1, 2)
    theta = np.array([t for _, _, t, _ in rows], dtype=np.float64)
    length = np.array([max(1.5 * r, 1.2) for *_, r in rows], dtype=np.float64)
    vectors = np.stack([length * np.cos(theta), length * np.sin(theta)], axis=1)
    return list(rr.Arrows2D.columns(origins=origins, vectors=vectors, colors=np.tile(_rgba((0, 0, 0)), (n, 1)),
                                    radii=np.full(n, ui(2.0), np.float32),
                                    draw_order=np.full(n, ORDER["heading"], np.float32)))


def _scan_columns(rows: list) -> list:
    n = len(rows)
    pts = np.concatenate([r.reshape(-1, 2) for r in rows]).astype(np.float32) if n else np.zeros((0, 2), np.float32)
    return (list(rr.Points2D.columns(positions=pts).partition([len(r) for r in rows]))
            + list(rr.Points2D.columns(radii=np.full(n, ui(1.5), np.float32), colors=np.tile(_rgba(SCAN_COLOR), (n, 1)),
                                       draw_order=np.full(n, ORDER["scan"], np.float32))))


def _text_columns(rows: list) -> list:
    """Texts, each with its level or none (a decision's line has none, as `rr.TextLog(text)`)."""
    levels = [lv for _, lv in rows if lv is not None]
    columns = list(rr.TextLog.columns(text=[t for t, _ in rows]))
    if levels:
        columns += list(rr.TextLog.columns(level=levels).partition([int(lv is not None) for _, lv in rows]))
    return columns


def _scalar_columns(rows: list) -> list:
    return list(rr.Scalars.columns(scalars=np.asarray(rows, dtype=np.float64)))


def _bar_columns(rows: list) -> list:
    """One bar per row (value, abscissa): TensorData columns built in Arrow directly (the SDK's
    `BarChart.columns` takes one tensor, not one per row)."""
    values, abscissa = (np.array([r[k] for r in rows], dtype=np.float64) for k in (0, 1))
    descriptors = {b.component_descriptor().component: b.component_descriptor()
                   for b in rr.BarChart([0.0], abscissa=[0.0]).as_component_batches()}
    return [rr.ComponentColumn(descriptors["BarChart:values"], _Arrow(_vectors(values))),
            rr.ComponentColumn(descriptors["BarChart:abscissa"], _Arrow(_vectors(abscissa)))]


class _Arrow:
    """An Arrow array as a component batch."""

    def __init__(self, array):
        self.array = array

    def as_arrow_array(self):
        return self.array


def _vectors(values: np.ndarray):
    """A TensorData array of one-element float64 vectors, one per value (what `rr.BarChart([v])`
    logs as its values)."""
    import pyarrow as pa

    struct = rr.components.TensorDataBatch(np.array([0.0])).as_arrow_array().type
    shape_f, names_f, buffer_f = (struct.field(k) for k in range(3))
    union = buffer_f.type
    f64 = [union.field(k).name for k in range(union.num_fields)].index("F64")
    n = len(values)
    offsets = pa.array(np.arange(n + 1, dtype=np.int32))
    shape = pa.ListArray.from_arrays(offsets, pa.array(np.ones(n, np.uint64)), type=shape_f.type)
    children = [pa.ListArray.from_arrays(offsets, pa.array(values), type=union.field(k).type) if k == f64
                else pa.array([], type=union.field(k).type) for k in range(union.num_fields)]
    buffer = pa.Array.from_buffers(union, n, [None, pa.py_buffer(np.full(n, union.type_codes[f64], np.int8).tobytes()),
                                              pa.py_buffer(np.arange(n, dtype=np.int32).tobytes())], children=children)
    return pa.StructArray.from_arrays([shape, pa.nulls(n, names_f.type), buffer], fields=[shape_f, names_f, buffer_f])


def _rgba(colour) -> np.ndarray:
    c = tuple(colour)
    return np.array(c + (255,) * (4 - len(c)), dtype=np.uint8)


_COLUMNS = {"robot": _robot_columns, "marker": _marker_columns, "heading": _heading_columns, "scan": _scan_columns,
            "text": _text_columns, "scalar": _scalar_columns, "bar": _bar_columns}


def _strips(lines, points: int):
    """Polylines of `points` (x, y) points each as one (N, points, 2) float32 array: Rerun takes
    it as the same strips as the list of lists, 40 times faster (450 skeleton edges: 9.7 ->
    0.25 ms); any other shape as given."""
    try:
        arr = np.asarray(lines, dtype=np.float32)
    except ValueError:  # ragged
        return [list(s) for s in lines]
    return arr.reshape(-1, points, 2) if arr.size == 0 or arr.shape[1:] == (points, 2) else [list(s) for s in lines]


class Recording:
    """A thin wrapper over a Rerun RecordingStream that knows the layout above."""

    def __init__(self, run_id: str, rrd_path: str = "", connect_url: str = "", trail_every: int = 10,
                 batch_views: int = 1):
        """`batch_views` (`log.batch_views`): the robot, scans, events, series and votes of this
        many views go out in one batch of columns (1: each as it is logged)."""
        self.rec = rr.RecordingStream(APP_ID, recording_id=run_id) if connect_url or rrd_path else None
        if connect_url and rrd_path:  # a file, and a viewer watching live (`up --serve-web`)
            self.rec.set_sinks(rr.FileSink(rrd_path), rr.GrpcSink(connect_url))
        elif connect_url:
            self.rec.connect_grpc(connect_url)
        elif rrd_path:
            self.rec.save(rrd_path)
        # else logging is disabled: every call below is a no-op
        self._trail = np.empty((1024, 2))  # the path so far, grown by doubling (re-logged whole every trail_every)
        self._trail_n = 0
        self.trail_every = max(1, trail_every)
        self.distance_m = 0.0
        self.batch_views = max(1, int(batch_views))
        self._batches = _Batches()
        self._held = 0  # views held back since the last batch
        self._lock = threading.Lock()  # a node logs from its Zenoh callbacks' threads too
        self._now = threading.local()  # like Rerun's, each thread's time is its own
        if self.rec is not None:
            for root in MAP_ROOTS:  # y-up: Rerun's 2-D view is y-down
                self.rec.log(root, rr.Transform3D(mat3x3=[[1, 0, 0], [0, -1, 0], [0, 0, 1]]), static=True)

    @property
    def enabled(self) -> bool:
        return self.rec is not None

    def set_time(self, step: int, sim_time_s: float) -> None:
        if self.rec is not None:
            self.rec.set_time("step", sequence=int(step))
            self.rec.set_time("sim_time", duration=float(sim_time_s))
            if self.batch_views > 1:
                self._now.at = (int(step), float(sim_time_s))
                with self._lock:
                    self._held += 1
                    if self._held > self.batch_views:
                        self._send()

    def _hold(self, entity: str, kind: str, payload) -> bool:
        """Keep a row for the next batch, at this thread's time; False when there is no batching
        (or no time set yet): log it now."""
        at = getattr(self._now, "at", None) if self.batch_views > 1 else None
        if at is None:
            return False
        with self._lock:
            self._batches.add(entity, kind, at[0], at[1], payload)
        return True

    def _send(self) -> None:
        self._held = 0
        self._batches.send(self.rec)

    def walls(self, segments: np.ndarray) -> None:
        if self.rec is None:
            return
        strips = np.asarray(segments, dtype=np.float32).reshape(-1, 2, 2)
        self.rec.log(WALLS, rr.LineStrips2D(strips, colors=[WALL_COLOR], radii=[ui(1.2)], draw_order=ORDER["walls"]),
                     static=True)
        if len(strips):
            pts = strips.reshape(-1, 2)
            self.rec.send_blueprint(blueprint((*pts.min(axis=0), *pts.max(axis=0))), make_active=True,
                                    make_default=True)

    def targets(self, targets: dict[str, list[tuple[float, float]]]) -> None:
        if self.rec is None:
            return
        for name, pts in targets.items():
            if pts:
                labels = [str(k) for k in range(len(pts))]
                self.rec.log(f"{TARGETS}/{name}", rr.Points2D(np.asarray(pts, dtype=np.float32), radii=[0.3],
                                                               colors=[(175, 175, 175)], labels=labels,
                                                               show_labels=False, draw_order=ORDER["target"] - 1),
                             static=True)

    def robot(self, x: float, y: float, theta: float, radius: float) -> None:
        if self.rec is None:
            return
        if self._hold(ROBOT, "robot", (x, y, theta, radius)):
            self._hold(ROBOT_MARKER, "marker", (x, y, theta, radius))
            self._hold(HEADING, "heading", (x, y, theta, radius))
            self._step_trail(x, y)
            return
        self.rec.log(ROBOT, rr.Points2D([[x, y]], radii=[radius], colors=[ROBOT_COLOR],
                                        draw_order=ORDER["robot"]))
        self.rec.log(ROBOT_MARKER, rr.Points2D([[x, y], [x, y]], radii=[ui(7), ui(4.5)],
                                               colors=[(0, 0, 0), ROBOT_COLOR], draw_order=ORDER["marker"]))
        length = max(1.5 * radius, 1.2)
        self.rec.log(HEADING, rr.Arrows2D(origins=[[x, y]], vectors=[[length * np.cos(theta), length * np.sin(theta)]],
                                          colors=[(0, 0, 0)], radii=[ui(2.0)], draw_order=ORDER["heading"]))
        self._step_trail(x, y)

    @property
    def trail(self) -> np.ndarray:
        """The robot's path so far, (N, 2)."""
        return self._trail[:self._trail_n]

    def _step_trail(self, x: float, y: float) -> None:
        n = self._trail_n
        if n:
            self.distance_m += float(np.hypot(x - self._trail[n - 1, 0], y - self._trail[n - 1, 1]))
        if n == len(self._trail):
            self._trail = np.concatenate([self._trail, np.empty_like(self._trail)])
        self._trail[n] = (x, y)
        self._trail_n = n + 1
        if self._trail_n % self.trail_every == 1 or self.trail_every == 1:
            self.flush_trail()
            self.metric(DISTANCE, self.distance_m)

    def flush_trail(self) -> None:
        if self.rec is not None and self._trail_n >= 2:
            self.rec.log(TRAIL, rr.LineStrips2D([self.trail.astype(np.float32)],
                                                colors=[TRAIL_COLOR], radii=[ui(1.0)], draw_order=ORDER["trail"]))

    def scan(self, x: float, y: float, theta: float, ranges: np.ndarray, angles: np.ndarray,
             range_max: float) -> None:
        if self.rec is None:
            return
        hit = ranges < range_max
        a = theta + angles[hit]
        r = ranges[hit]
        pts = np.stack([x + r * np.cos(a), y + r * np.sin(a)], axis=1).astype(np.float32)
        if self._hold(SCAN, "scan", pts):
            return
        self.rec.log(SCAN, rr.Points2D(pts, radii=[ui(1.5)], colors=[SCAN_COLOR], draw_order=ORDER["scan"]))

    def passage_grid(self, cells: np.ndarray, colours: np.ndarray, obstructed: np.ndarray, cell_m: float) -> None:
        """Passage cells (N, 2) centres with RGBA colours, obstructed cells (M, 2) centres."""
        if self.rec is None:
            return
        cells = np.asarray(cells, np.float32).reshape(-1, 2)
        obstructed = np.asarray(obstructed, np.float32).reshape(-1, 2)
        # one half-size per box: Boxes2D draws as many boxes as it has half-sizes
        self.rec.log(PASSAGES, rr.Boxes2D(centers=cells, half_sizes=np.full(cells.shape, cell_m / 2, np.float32),
                                          colors=np.asarray(colours, np.uint8).reshape(-1, 4),
                                          radii=[ui(0.3)], draw_order=ORDER["passages"]))
        self.rec.log(OBSTRUCTED, rr.Boxes2D(centers=obstructed, half_sizes=np.full(obstructed.shape, cell_m / 2,
                                                                                   np.float32),
                                            colors=[(255, 150, 190, 90)], radii=[ui(0.3)],
                                            draw_order=ORDER["obstructed"]))

    def exploration_ended(self, x: float, y: float, why: str) -> None:
        """Mark the model exploration left: where it ended, and no candidates pursued any more."""
        if self.rec is None:
            return
        self.rec.log(ENDED, rr.Points2D([[x, y]], radii=[ui(6)], colors=[(90, 90, 90)],
                                        labels=[f"exploration ended ({why})"],
                                        show_labels=True, draw_order=ORDER["ended"]))
        self.rec.log(CANDIDATE, rr.Clear(recursive=False))
        self.rec.log(CANDIDATES, rr.Clear(recursive=False))

    def stretches(self, path: str, segments: list[tuple[tuple[float, float], tuple[float, float]]],
                  colour=(250, 200, 0), faint: bool = False) -> None:
        if self.rec is not None:
            self.rec.log(path, rr.LineStrips2D(_strips(segments, 2), colors=[colour],
                                               radii=[ui(1.0 if faint else 2.0)],
                                               draw_order=ORDER["candidates"] if faint else ORDER["edges"]))

    def skeleton(self, regions: np.ndarray, edges: list[list[tuple[float, float]]]) -> None:
        """Regions (N, 3) x, y, radius as translucent discs; edges as polylines through their endpoints."""
        if self.rec is None:
            return
        r = np.asarray(regions, np.float32).reshape(-1, 3)
        self.rec.log(REGIONS, rr.Points2D(r[:, :2], radii=r[:, 2], colors=[REGION_COLOR],
                                          draw_order=ORDER["regions"]))
        self.rec.log(EDGES, rr.LineStrips2D(_strips(edges, 4), colors=[EDGE_COLOR], radii=[ui(1.5)],
                                            draw_order=ORDER["edges"]))

    def spatial_model(self, model) -> None:
        """The spatial model learned in travel (`shared.spatial.SpatialModel`): exits, doors (a disc
        as wide as the door), trails through their markers, and the conveyor cells trails crossed,
        the busier the more opaque."""
        if self.rec is None:
            return
        ex = np.array([[e.x, e.y] for e in model.exits], np.float32).reshape(-1, 2)
        self.rec.log(EXITS, rr.Points2D(ex, radii=[0.12], colors=[(220, 40, 40)], draw_order=ORDER["exits"]))
        dr = np.array([[d.x, d.y, max(0.15, d.width_m / 2)] for d in model.doors], np.float32).reshape(-1, 3)
        self.rec.log(DOORS, rr.Points2D(dr[:, :2], radii=dr[:, 2], colors=[(245, 205, 130)],
                                        draw_order=ORDER["doors"]))
        self.rec.log(TRAILS, rr.LineStrips2D([np.asarray(t.markers, np.float32).reshape(-1, 2) for t in model.trails
                                              if len(t.markers) >= 2], colors=[(120, 60, 200)], radii=[ui(1.0)],
                                             draw_order=ORDER["trails"]))
        c = model.conveyors
        if c is not None and c.counts.size and c.counts.max() > 0:
            i, j = np.nonzero(c.counts)
            n = c.counts[i, j]
            centres = np.stack([c.x0 + (i + 0.5) * c.cell_m, c.y0 + (j + 0.5) * c.cell_m], axis=1).astype(np.float32)
            alpha = (40 + 180 * n / n.max()).astype(np.uint8)
            colours = np.stack([np.full_like(alpha, 60), np.full_like(alpha, 180), np.full_like(alpha, 220), alpha], 1)
            self.rec.log(CONVEYORS, rr.Boxes2D(centers=centres, half_sizes=np.full(centres.shape, c.cell_m / 2,
                                                                                    np.float32),
                                               colors=colours, radii=[ui(0.6)], draw_order=ORDER["conveyors"]))

    def plan(self, target: tuple[float, float], waypoints: list[tuple[float, float]]) -> None:
        if self.rec is None:
            return
        self.rec.log(TARGET, rr.Points2D([target], radii=[ui(6)], colors=[PLAN_COLOR], draw_order=ORDER["target"]))
        self.rec.log(PLAN, rr.LineStrips2D([np.asarray(waypoints, np.float32).reshape(-1, 2)] if waypoints else [],
                                           colors=[PLAN_COLOR], radii=[ui(2.0)], draw_order=ORDER["plan"]))

    def decision(self, tier: int, advisor: str, action: str, reason: str, totals=(), votes=()) -> None:
        """One decision in the arbiter's log, and with tier 3 the votes as bars: `votes` gives
        (action name, total) for every action of the set in order, 0 for a vetoed one (one bar
        entity per action, so each is named and stays at its place); without it, the `totals`
        of the surviving actions by number."""
        if self.rec is None:
            return
        self.event(f"tier {tier} {advisor}: {action} ({reason})", level=None, path=ARBITER_EVENTS)
        if totals:
            for position, (name, total) in enumerate(votes or [(f"action_{k}", t) for k, t in enumerate(totals)]):
                if not self._hold(f"{VOTES}/{name}", "bar", (float(total), float(position))):
                    self.rec.log(f"{VOTES}/{name}", rr.BarChart([float(total)], abscissa=[float(position)]))

    def metric(self, path: str, value: float) -> None:
        if self.rec is not None and not self._hold(path, "scalar", float(value)):
            self.rec.log(path, rr.Scalars(float(value)))

    def event(self, text: str, level: str | None = "INFO", path: str = SIM_EVENTS) -> None:
        if self.rec is not None and not self._hold(path, "text", (text, level)):
            self.rec.log(path, rr.TextLog(text, level=level))

    def close(self) -> None:
        """Flush and write the footer: a recording not closed is still readable, but slower to open."""
        if self.rec is not None:
            self.flush_trail()
            with self._lock:
                self._send()
            self.rec.flush()
            self.rec.disconnect()
            self.rec = None


def kept_path(path: str) -> str:
    """`path`, or when a file is there already (a restarted service's crashed recording) the
    next free `name.N.ext` beside it: what the dead process wrote is never overwritten."""
    from pathlib import Path

    if not path or not Path(path).exists():
        return path or ""
    p = Path(path)
    n = 1
    while (again := p.with_name(f"{p.stem}.{n}{p.suffix}")).exists():
        n += 1
    return str(again)


def merge_rrd(parts, out: str) -> None:
    """Merge every `.rrd` in the folder `parts` (one per service) into `out` (`rerun rrd merge`)."""
    import subprocess
    import sys
    from pathlib import Path

    pieces = sorted(str(p) for p in Path(parts).glob("*.rrd"))
    merged = subprocess.run([sys.executable, "-m", "rerun", "rrd", "merge", *pieces, "-o", out],
                            capture_output=True, text=True)
    if merged.returncode != 0:
        raise RuntimeError(f"rerun rrd merge failed: {merged.stderr}")


def print_figures(figures: dict, as_json: bool = False, width: int = 18) -> None:
    """Figures on the terminal: `key: value` lines, or JSON."""
    import json

    if as_json:
        print(json.dumps(figures, indent=2))
        return
    for key, value in figures.items():
        print(f"{key:>{width}}: {value}")
