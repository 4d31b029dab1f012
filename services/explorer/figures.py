"""Pictures like the paper's Figure 3 (passages in blue shades, obstructed cells pink) and
Figure 4 (regions as circles, edges between their endpoints), over the walls."""

from __future__ import annotations

import colorsys
from pathlib import Path

from worlds.model import World
from worlds.render import MapCanvas

from .grid import PassageGrid
from .skeleton import Skeleton

OBSTRUCTED_FILL = (255, 150, 190, 150)
REGION = (20, 140, 60)
EDGE = (230, 120, 0)


def passage_colour(k: int) -> tuple[int, int, int, int]:
    """Blues that differ from passage to passage (golden-ratio hue steps within the blue band)."""
    hue = 0.55 + 0.12 * ((k * 0.618) % 1.0)
    r, g, b = colorsys.hsv_to_rgb(hue, 0.55 + 0.3 * ((k * 0.381) % 1.0), 0.95)
    return int(r * 255), int(g * 255), int(b * 255), 170


def skeleton_on(canvas: MapCanvas, skeleton: Skeleton, width: int = 2) -> None:
    """The skeleton as Figure 4 draws it: each edge from a region's centre through its two
    endpoints to the other's centre, and the regions as circles."""
    for e in skeleton.edges.values():
        a, b = skeleton.regions[e.a], skeleton.regions[e.b]
        canvas.polyline([(a.x, a.y), e.endpoint_a, e.endpoint_b, (b.x, b.y)], EDGE, width=width)
    canvas.circles([(r.x, r.y, r.radius) for r in skeleton.regions], REGION, width=width)


def exploration_png(world: World, grid: PassageGrid, skeleton: Skeleton, path, out: str | Path,
                    caption: str = "") -> tuple[int, int]:
    canvas = MapCanvas(world, areas=False)
    cells, fills = [], []
    for i, j, k in grid.passage_cells():
        x0, y0 = grid.x0 + i * grid.cell, grid.y0 + j * grid.cell
        cells.append((x0, y0, x0 + grid.cell, y0 + grid.cell))
        fills.append(passage_colour(int(k)))
    for i, j in grid.obstructed_cells():
        x0, y0 = grid.x0 + i * grid.cell, grid.y0 + j * grid.cell
        cells.append((x0, y0, x0 + grid.cell, y0 + grid.cell))
        fills.append(OBSTRUCTED_FILL)
    canvas.rects(cells, fills)
    canvas.walls()
    canvas.polyline(path, (150, 150, 150), width=1, name="- path")
    skeleton_on(canvas, skeleton, width=2)
    canvas.legend += [("passages (blue)", (40, 110, 220)), ("obstructed (pink)", (230, 90, 150)),
                      ("regions", REGION), ("edges", EDGE)]
    canvas.robot(world.start.x, world.start.y, world.start.theta)
    return canvas.save(out, caption or f"{world.name}: {len(skeleton.regions)} regions, "
                                       f"{len(skeleton.edges)} edges")
