"""What the robot learned, saved for ROS users (`semaforr map save`, `semaforr explore --map`):

- PREFIX.yaml + PREFIX.pgm: the robot's sensed map (every cell a beam crossed is free, every
  cell one ended in occupied, the rest unknown) as map_server loads it; its `start` key is where
  the robot started, so `semaforr explore PREFIX.yaml` explores it from there;
- PREFIX-route.geojson: the skeleton as a Nav2 Route Server graph (`services.explorer.export`);
- PREFIX-skeleton.graphml: the skeleton for networkx, Gephi or yEd.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

from shared.bag import BagSample, puts
from shared.messages import MessageError, SkeletonUpdate, View, WorldInfo, decode

from .ros2 import sensed_cells

CELL_M = 0.1


def sensed_map(bounds, cell_m: float = CELL_M):
    """A sensed map for saving: every beam marks the cells it crossed (beam_stride 1), so free
    space far out is not speckled with cells no beam happened to cross."""
    from services.advisors.sensed import SensedMap

    return SensedMap(bounds, cell_m=cell_m, beam_stride=1)


def save_map_files(prefix: str | Path, sensed, start: tuple[float, float, float] | None,
                   skeleton: tuple[list, list] | None) -> list[str]:
    from services.explorer.export import save_graphs
    from worlds.rosmap import save_rosmap

    prefix = Path(prefix)
    written = []
    if sensed is not None:
        yaml, pgm = save_rosmap(prefix.with_name(prefix.name + ".yaml"), sensed_cells(sensed.hit, sensed.seen),
                                sensed.origin, sensed.cell, start)
        written += [str(yaml), str(pgm)]
    if skeleton is not None and skeleton[0]:
        written += [str(p) for p in save_graphs(prefix, *skeleton)]
    return written


def map_of_recording(samples: Iterable[BagSample], prefix: str | Path, cell_m: float = CELL_M,
                     bounds=None) -> list[str]:
    """From a bus recording: the sensed map of every view, the newest skeleton the explorer published."""
    from services.explorer.export import from_update

    sensed, start, newest = None, None, None
    for name, s in puts(samples):
        try:
            if name == "sim/world" and bounds is None:
                bounds = decode(s.payload, WorldInfo).bounds
            elif name == "sim/view" and bounds is not None:
                v = decode(s.payload, View)
                sensed = sensed or sensed_map(bounds, cell_m)
                start = start or (v.pose.x, v.pose.y, v.pose.theta)
                sensed.observe(v)
            elif name == "explorer/skeleton":
                newest = decode(s.payload, SkeletonUpdate)
        except MessageError:
            continue
    return save_map_files(prefix, sensed, start, from_update(newest) if newest is not None else None)
