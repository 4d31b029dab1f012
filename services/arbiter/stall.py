"""A stalled robot retraces its own trail: the navigator's change of strategy when a target
makes no progress.

Stalled: for `stall_decisions` decisions the robot has neither entered a cell of
`progress_cell_m` it had not stood in during this target nor passed a waypoint of its plan. That
is the class of failure behind a stranded run: two tier-1 rules undoing each other's moves
(FindAWay heading back through a gap the body cannot take, GetOut turning away from it) loop
the robot between two poses for the rest of its target, and of every target after it.

The way out is the way in (the authors' GetOut retraces the trail too): the positions the robot
itself held before it entered the stalled area, walked back until they lie `back_m` from it.
Those positions are known to fit the body. They go in front of the plan's remaining waypoints,
so the advisors head for them as for any waypoint, and the plan resumes where the robot stands
once they are passed. Each further stall in the same target walks back twice as far.

Everything here depends only on the positions the robot held and the waypoints it passed, so a
restarted arbiter that replays the target's views stalls and retraces at the same steps.
"""

from __future__ import annotations

import math

import numpy as np

from shared.geometry import wrap_angle


class ProgressWatch:
    """Per target: the cells stood in, and when progress was last made."""

    def __init__(self, stall_decisions: int, cell_m: float = 1.0):
        self.stall_decisions = int(stall_decisions)
        self.cell = float(cell_m)
        self.begin(0)

    def begin(self, action: int) -> None:
        self.cells: set[tuple[int, int]] = set()
        self.last_progress = action
        self.waypoint = 0
        self.stalls = 0

    def observe(self, x: float, y: float, action: int, next_waypoint: int) -> bool:
        """Note where the robot stands after `action` actions of this target; whether it is
        stalled (no new cell and no waypoint passed for `stall_decisions` decisions)."""
        cell = (math.floor(x / self.cell), math.floor(y / self.cell))
        if cell not in self.cells or next_waypoint > self.waypoint:
            self.cells.add(cell)
            self.last_progress = action
        self.waypoint = max(self.waypoint, next_waypoint)
        return 0 < self.stall_decisions <= action - self.last_progress

    def retraced(self, action: int, next_waypoint: int) -> None:
        """A retrace begins: it counts as progress, and the plan's waypoints start afresh."""
        self.stalls += 1
        self.last_progress = action
        self.waypoint = next_waypoint


class SpinWatch:
    """Per target: how far the robot has turned where it stands since it last moved. The authors'
    GetOut, once its four quarter turns in place got the robot nowhere, retraces the trail
    (Tier1Advisor::advisorGetOut); a robot whose rules keep turning it, each toward something the
    next one turns it away from, turns a full circle and more without a forward move that counts.
    Poses only, so a restarted arbiter that replays the target's views spins at the same steps."""

    def __init__(self, full_rad: float, moved_m: float = 0.05):
        self.full_rad = float(full_rad)
        self.moved_m = float(moved_m)
        self.begin()

    def begin(self) -> None:
        self.anchor: tuple[float, float] | None = None
        self.heading = 0.0
        self.turned = 0.0
        self.spins = 0

    def observe(self, x: float, y: float, theta: float) -> bool:
        """Note the robot's pose at a decision; whether it has now turned `full_rad` in place."""
        if self.anchor is None or math.hypot(x - self.anchor[0], y - self.anchor[1]) > self.moved_m:
            self.anchor, self.heading, self.turned = (x, y), theta, 0.0
            return False
        self.turned += abs(wrap_angle(theta - self.heading))
        self.heading = theta
        return 0.0 < self.full_rad <= self.turned

    def retraced(self) -> None:
        self.turned = 0.0
        self.spins += 1


def retrace_waypoints(path: np.ndarray, recent: int, back_m: float, spacing_m: float = 0.4) -> list[tuple[float, float]]:
    """The way back along `path` ((N, 2) positions, oldest first) out of the area of its last
    `recent` positions: from the position it entered that area by, back to the first one
    `back_m` beyond the area's edge, every position at least `spacing_m` from the one kept
    before it (the entry and the last are always kept). Empty when the path never left the
    area (nothing to retrace)."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(path) < 2 or recent < 1:
        return []
    area = path[-recent:]
    centre = area.mean(axis=0)
    radius = float(np.hypot(*(area - centre).T).max())
    d = np.hypot(*(path - centre).T)
    outside = np.flatnonzero(d > radius + 1e-9)
    if len(outside) == 0:
        return []
    exit_at = int(outside[-1])  # the last position before the robot entered the area
    far = np.flatnonzero(d[:exit_at + 1] >= radius + back_m)
    stop = int(far[-1]) if len(far) else 0
    way = path[stop:exit_at + 2][::-1]  # from the entry (inside the area) back to `stop`
    return _thinned([(float(x), float(y)) for x, y in way], spacing_m)


def _thinned(way: list[tuple[float, float]], spacing_m: float) -> list[tuple[float, float]]:
    """The first and last points, and between them each at least `spacing_m` from the one kept before."""
    kept = [way[0]]
    for p in way[1:-1]:
        if math.hypot(p[0] - kept[-1][0], p[1] - kept[-1][1]) >= spacing_m:
            kept.append(p)
    if len(way) > 1:
        kept.append(way[-1])
    return kept


def retrace_waypoints_reference(path, recent: int, back_m: float, spacing_m: float = 0.4):
    """The slow definition `retrace_waypoints` must equal: one position at a time."""
    pts = [(float(x), float(y)) for x, y in path]
    if len(pts) < 2 or recent < 1:
        return []
    area = pts[-recent:]
    cx, cy = sum(p[0] for p in area) / len(area), sum(p[1] for p in area) / len(area)
    radius = max(math.hypot(p[0] - cx, p[1] - cy) for p in area)
    exit_at = None
    for i in range(len(pts) - 1, -1, -1):
        if math.hypot(pts[i][0] - cx, pts[i][1] - cy) > radius + 1e-9:
            exit_at = i
            break
    if exit_at is None:
        return []
    stop = 0
    for i in range(exit_at, -1, -1):
        if math.hypot(pts[i][0] - cx, pts[i][1] - cy) >= radius + back_m:
            stop = i
            break
    return _thinned(list(reversed(pts[stop:exit_at + 2])), spacing_m)
