"""Rerun logging: one entity-path layout and two timelines for every service.

Layout (all in metres, world frame, y up):

| entity path            | archetype      | what                                  |
|------------------------|----------------|---------------------------------------|
| `world/walls`          | LineStrips2D   | the walls (static)                    |
| `world/targets/<list>` | Points2D       | a world's target lists (static)       |
| `world/robot`          | Points2D       | the robot's disc (radius = body)      |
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
| `explorer/events`      | TextLog        | passages begun and ended, travel       |
| `plan/waypoints`       | LineStrips2D   | the current target's plan (waypoints)  |
| `plan/target`          | Points2D       | the current target                     |
| `arbiter/votes`        | BarChart       | tier 3: each surviving action's total  |
| `arbiter/events`       | TextLog        | each decision: tier, advisor, reason   |

Timelines: `step` (sequence: the view number) and `sim_time` (duration, seconds).
A recording goes to an `.rrd` file by default; `connect` streams to a viewer instead.
Several processes may log to one recording by sharing its recording id (the run id).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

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

WALL_COLOR = (60, 60, 70)
ROBOT_COLOR = (230, 120, 20)
SCAN_COLOR = (220, 30, 60)
TRAIL_COLOR = (40, 120, 220)


class Recording:
    """A thin wrapper over a Rerun RecordingStream that knows the layout above."""

    def __init__(self, run_id: str, rrd_path: str = "", connect_url: str = "", trail_every: int = 10):
        self.rec = rr.RecordingStream(APP_ID, recording_id=run_id)
        if connect_url:
            self.rec.connect_grpc(connect_url)
        elif rrd_path:
            self.rec.save(rrd_path)
        else:
            self.rec = None  # logging disabled: every call below is a no-op
        self.trail: list[tuple[float, float]] = []
        self.trail_every = max(1, trail_every)

    @property
    def enabled(self) -> bool:
        return self.rec is not None

    def set_time(self, step: int, sim_time_s: float) -> None:
        if self.rec is not None:
            self.rec.set_time("step", sequence=int(step))
            self.rec.set_time("sim_time", duration=float(sim_time_s))

    def walls(self, segments: np.ndarray) -> None:
        if self.rec is None:
            return
        strips = np.asarray(segments, dtype=np.float32).reshape(-1, 2, 2)
        self.rec.log(WALLS, rr.LineStrips2D(strips, colors=[WALL_COLOR], radii=[0.04]), static=True)

    def targets(self, targets: dict[str, list[tuple[float, float]]]) -> None:
        if self.rec is None:
            return
        for name, pts in targets.items():
            if pts:
                labels = [str(k) for k in range(len(pts))]
                self.rec.log(f"{TARGETS}/{name}", rr.Points2D(np.asarray(pts, dtype=np.float32), radii=[0.3],
                                                               labels=labels, show_labels=False), static=True)

    def robot(self, x: float, y: float, theta: float, radius: float) -> None:
        if self.rec is None:
            return
        self.rec.log(ROBOT, rr.Points2D([[x, y]], radii=[radius], colors=[ROBOT_COLOR]))
        self.rec.log(HEADING, rr.Arrows2D(origins=[[x, y]], vectors=[[radius * 1.5 * np.cos(theta),
                                                                      radius * 1.5 * np.sin(theta)]],
                                          colors=[ROBOT_COLOR]))
        self.trail.append((x, y))
        if len(self.trail) % self.trail_every == 1 or self.trail_every == 1:
            self.flush_trail()

    def flush_trail(self) -> None:
        if self.rec is not None and len(self.trail) >= 2:
            self.rec.log(TRAIL, rr.LineStrips2D([np.asarray(self.trail, dtype=np.float32)],
                                                colors=[TRAIL_COLOR], radii=[0.05]))

    def scan(self, x: float, y: float, theta: float, ranges: np.ndarray, angles: np.ndarray,
             range_max: float) -> None:
        if self.rec is None:
            return
        hit = ranges < range_max
        a = theta + angles[hit]
        r = ranges[hit]
        pts = np.stack([x + r * np.cos(a), y + r * np.sin(a)], axis=1).astype(np.float32)
        self.rec.log(SCAN, rr.Points2D(pts, radii=[0.05], colors=[SCAN_COLOR]))

    def passage_grid(self, cells: np.ndarray, colours: np.ndarray, obstructed: np.ndarray, cell_m: float) -> None:
        """Passage cells (N, 2) centres with RGBA colours, obstructed cells (M, 2) centres."""
        if self.rec is None:
            return
        half = [[cell_m / 2, cell_m / 2]]
        self.rec.log(PASSAGES, rr.Boxes2D(centers=np.asarray(cells, np.float32).reshape(-1, 2), half_sizes=half,
                                          colors=np.asarray(colours, np.uint8).reshape(-1, 4)))
        self.rec.log(OBSTRUCTED, rr.Boxes2D(centers=np.asarray(obstructed, np.float32).reshape(-1, 2),
                                            half_sizes=half, colors=[(255, 150, 190, 150)]))

    def stretches(self, path: str, segments: list[tuple[tuple[float, float], tuple[float, float]]],
                  colour=(250, 200, 0)) -> None:
        if self.rec is not None:
            self.rec.log(path, rr.LineStrips2D([list(s) for s in segments], colors=[colour], radii=[0.08]))

    def skeleton(self, regions: np.ndarray, edges: list[list[tuple[float, float]]]) -> None:
        """Regions (N, 3) x, y, radius as translucent discs; edges as polylines through their endpoints."""
        if self.rec is None:
            return
        r = np.asarray(regions, np.float32).reshape(-1, 3)
        self.rec.log(REGIONS, rr.Points2D(r[:, :2], radii=r[:, 2], colors=[(20, 160, 60, 90)]))
        self.rec.log(EDGES, rr.LineStrips2D(edges, colors=[(230, 120, 0)], radii=[0.06]))

    def spatial_model(self, model) -> None:
        """The spatial model learned in travel (`shared.spatial.SpatialModel`): exits, doors (a disc
        as wide as the door), trails through their markers, and the conveyor cells trails crossed,
        the busier the more opaque."""
        if self.rec is None:
            return
        ex = np.array([[e.x, e.y] for e in model.exits], np.float32).reshape(-1, 2)
        self.rec.log(EXITS, rr.Points2D(ex, radii=[0.12], colors=[(220, 40, 40)]))
        dr = np.array([[d.x, d.y, max(0.15, d.width_m / 2)] for d in model.doors], np.float32).reshape(-1, 3)
        self.rec.log(DOORS, rr.Points2D(dr[:, :2], radii=dr[:, 2], colors=[(240, 160, 0, 140)]))
        self.rec.log(TRAILS, rr.LineStrips2D([np.asarray(t.markers, np.float32).reshape(-1, 2) for t in model.trails
                                              if len(t.markers) >= 2], colors=[(120, 60, 200)], radii=[0.05]))
        c = model.conveyors
        if c is not None and c.counts.size and c.counts.max() > 0:
            i, j = np.nonzero(c.counts)
            n = c.counts[i, j]
            centres = np.stack([c.x0 + (i + 0.5) * c.cell_m, c.y0 + (j + 0.5) * c.cell_m], axis=1).astype(np.float32)
            alpha = (40 + 180 * n / n.max()).astype(np.uint8)
            colours = np.stack([np.full_like(alpha, 60), np.full_like(alpha, 180), np.full_like(alpha, 220), alpha], 1)
            self.rec.log(CONVEYORS, rr.Boxes2D(centers=centres, half_sizes=[[c.cell_m / 2, c.cell_m / 2]],
                                               colors=colours))

    def plan(self, target: tuple[float, float], waypoints: list[tuple[float, float]]) -> None:
        if self.rec is None:
            return
        self.rec.log(TARGET, rr.Points2D([target], radii=[0.4], colors=[(200, 0, 200)]))
        self.rec.log(PLAN, rr.LineStrips2D([np.asarray(waypoints, np.float32).reshape(-1, 2)] if waypoints else [],
                                           colors=[(200, 0, 200)], radii=[0.1]))

    def decision(self, tier: int, advisor: str, action: str, reason: str, totals=()) -> None:
        if self.rec is None:
            return
        self.rec.log(ARBITER_EVENTS, rr.TextLog(f"tier {tier} {advisor}: {action} ({reason})"))
        if totals:
            self.rec.log(VOTES, rr.BarChart(np.asarray(totals, dtype=np.float32)))

    def event(self, text: str, level: str = "INFO", path: str = SIM_EVENTS) -> None:
        if self.rec is not None:
            self.rec.log(path, rr.TextLog(text, level=level))

    def close(self) -> None:
        """Flush and write the footer: a recording not closed is still readable, but slower to open."""
        if self.rec is not None:
            self.flush_trail()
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
