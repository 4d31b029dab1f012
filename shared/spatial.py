"""The spatial model SemaFORR learns in travel, beside the skeleton: exits, doors, trails and
conveyors (paper IV: "SemaFORR continues to modify its skeleton after exploration, when it
visits targets"; the pieces are the authors' code's, see the README).

- `Exit`: where the robot's path crossed a region's boundary on its way out, and the region it
  went to next.
- `Door`: neighbouring exits of one region, grouped: one way out of it.
- `Trail`: one target's path, cleaned to markers that each see the next.
- `Conveyors`: a grid of about 2 m counting how often trails cross each cell.

This module holds the model's data and what the advisors ask of it, and its message
(`to_message` / `from_message`: `shared.messages.SpatialModelUpdate`). It does no I/O. Indices
of regions are indices into the skeleton's region list of the same version. How it is learned:
`services.arbiter.learning`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Exit:
    """Where a path left region `region`: the point on its circle, and the region it entered
    next (-1: none before the path ended)."""

    x: float
    y: float
    region: int
    to: int = -1


@dataclass(frozen=True)
class Door:
    """Neighbouring exits of one region, grouped: the arc of the circle they span, as its centre
    point, its width along the circle, and the exits in it (indices into `SpatialModel.exits`)."""

    region: int
    x: float
    y: float
    width_m: float
    exits: tuple[int, ...]


@dataclass(frozen=True)
class Trail:
    """One target's path, cleaned to markers that each see the next (first: where the target
    began; last: where it ended)."""

    target: tuple[float, float]
    markers: tuple[tuple[float, float], ...]


@dataclass
class Conveyors:
    """How often trails cross each cell of a grid over the footprint (`counts[i, j]`: cell i
    along x, j along y)."""

    x0: float
    y0: float
    cell_m: float
    counts: np.ndarray  # (nx, ny) integers

    def cell(self, x: float, y: float) -> tuple[int, int] | None:
        i, j = int(math.floor((x - self.x0) / self.cell_m)), int(math.floor((y - self.y0) / self.cell_m))
        if 0 <= i < self.counts.shape[0] and 0 <= j < self.counts.shape[1]:
            return i, j
        return None

    def at(self, x: float, y: float) -> int:
        """Trail crossings of the cell holding (x, y); 0 outside the grid."""
        c = self.cell(x, y)
        return int(self.counts[c]) if c is not None else 0

    def strength(self, x: float, y: float) -> float:
        """`at(x, y)` over the busiest cell's count: 0 (never crossed) to 1."""
        top = int(self.counts.max()) if self.counts.size else 0
        return self.at(x, y) / top if top > 0 else 0.0

    def strengths(self, xs, ys) -> np.ndarray:
        """`strength` of many points at once (the advisors ask it of every action's end)."""
        xs, ys = np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)
        top = int(self.counts.max()) if self.counts.size else 0
        if top <= 0:
            return np.zeros(np.broadcast(xs, ys).shape)
        i, j = np.floor((xs - self.x0) / self.cell_m).astype(int), np.floor((ys - self.y0) / self.cell_m).astype(int)
        inside = (i >= 0) & (i < self.counts.shape[0]) & (j >= 0) & (j < self.counts.shape[1])
        return np.where(inside, self.counts[np.where(inside, i, 0), np.where(inside, j, 0)], 0) / top


@dataclass
class SpatialModel:
    """Everything learned in travel beyond the skeleton's regions and edges."""

    version: int = 0
    exits: list[Exit] = field(default_factory=list)
    doors: list[Door] = field(default_factory=list)
    trails: list[Trail] = field(default_factory=list)
    conveyors: Conveyors | None = None
    skeleton_version: int = 0  # the skeleton whose regions `Exit.region` and `Door.region` index

    def to_message(self, run_id: str):
        from .messages import DoorMsg, ExitMsg, SpatialModelUpdate, TrailMsg

        c = self.conveyors
        counts = c.counts if c is not None else np.zeros((0, 0), dtype=np.int64)
        return SpatialModelUpdate(
            run_id, self.version, self.skeleton_version, [ExitMsg(e.x, e.y, e.region, e.to) for e in self.exits],
            [DoorMsg(d.region, d.x, d.y, d.width_m, list(d.exits)) for d in self.doors],
            [TrailMsg(t.target[0], t.target[1], np.asarray(t.markers, dtype="<f8").reshape(-1, 2).tobytes())
             for t in self.trails],
            c.x0 if c is not None else 0.0, c.y0 if c is not None else 0.0, c.cell_m if c is not None else 2.0,
            int(counts.shape[0]), int(counts.shape[1]), counts.astype("<i4").tobytes())

    @classmethod
    def from_message(cls, msg) -> "SpatialModel":
        counts = np.frombuffer(msg.counts, dtype="<i4").astype(np.int64).reshape(msg.nx, msg.ny)
        return cls(msg.version, [Exit(e.x, e.y, e.region, e.to) for e in msg.exits],
                   [Door(d.region, d.x, d.y, d.width_m, tuple(d.exits)) for d in msg.doors],
                   [Trail((t.tx, t.ty), tuple(map(tuple, np.frombuffer(t.markers, dtype="<f8").reshape(-1, 2).tolist())))
                    for t in msg.trails],
                   Conveyors(msg.x0, msg.y0, msg.cell_m, counts) if msg.nx * msg.ny else None, msg.skeleton_version)

    def summary(self) -> dict:
        """What a run's JSON says of it: how many exits, doors, trails, markers and conveyor cells
        crossed at least once (and the busiest cell's count)."""
        c = self.conveyors
        return {"version": self.version, "exits": len(self.exits), "doors": len(self.doors),
                "trails": len(self.trails), "markers": sum(len(t.markers) for t in self.trails),
                "conveyor_cells": int((c.counts > 0).sum()) if c is not None else 0,
                "conveyor_max": int(c.counts.max()) if c is not None and c.counts.size else 0}

    def exits_of(self, region: int) -> list[Exit]:
        return list(self._by_region()[0].get(region, ()))

    def doors_of(self, region: int) -> list[Door]:
        return list(self._by_region()[1].get(region, ()))

    def leads_to(self, region: int) -> set[int]:
        """The regions the robot has gone to from `region` (through its exits)."""
        return {e.to for e in self._by_region()[0].get(region, ()) if e.to >= 0}

    def _by_region(self) -> tuple[dict[int, list[Exit]], dict[int, list[Door]]]:
        """The exits and the doors of each region, in their order: the advisors ask about a few
        regions each decision, of a model with hundreds of exits. Made again when the lists are
        replaced or grow (a model is learned by adding to them)."""
        kept = self.__dict__.get("_region_index")  # (the lists indexed, held; their lengths; the index)
        if (kept is None or kept[0][0] is not self.exits or kept[0][1] is not self.doors
                or kept[1] != (len(self.exits), len(self.doors))):
            exits: dict[int, list[Exit]] = {}
            doors: dict[int, list[Door]] = {}
            for e in self.exits:
                exits.setdefault(e.region, []).append(e)
            for d in self.doors:
                doors.setdefault(d.region, []).append(d)
            kept = self.__dict__["_region_index"] = ((self.exits, self.doors), (len(self.exits), len(self.doors)),
                                                     exits, doors)
        return kept[2], kept[3]

    def dead_end(self, region: int) -> bool:
        """A region the robot has left only toward one place (the way it came): a dead end, as far
        as travel knows. A region never left is not called one."""
        return len(self.exits_of(region)) > 0 and len(self.leads_to(region)) <= 1
