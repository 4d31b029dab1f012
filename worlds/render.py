"""A picture and a summary of a world, for checking an import or a generated floor by eye.

`render_png` draws, y up: truth areas as faint fills (hallway light blue, room light yellow,
doorway green), walls dark, each target list's targets as crosses in the list's colour
(numbered when a list is short), the start pose as the robot's 0.4 m body with a heading tick,
any `extra` paths, a scale bar in metres and the world's name. Pillow only.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .model import World
from .raster import free_area_m2

ROBOT_RADIUS_M = 0.4
MARGIN_PX = 40  # room around the map for the title (top) and the scale bar (bottom)

_AREA_FILL = {"hallway": (170, 210, 255, 90), "room": (255, 240, 150, 90), "doorway": (80, 200, 90, 110)}
_WALL = (25, 25, 30)
_START = (220, 30, 30)
_LIST_COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (148, 103, 189), (140, 86, 75),
                 (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207), (214, 39, 40)]
_NUMBER_LABELS_UP_TO = 60  # total targets; beyond that numbers only clutter the picture


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # pragma: no cover - Pillow without FreeType sizes
        return ImageFont.load_default()


def scale_for(world: World, px_per_m: float | None = None, max_px: int = 2000) -> float:
    """Pixels per metre: the given scale, else the largest that keeps the whole image,
    margins included, within `max_px` on its longer side."""
    if px_per_m is not None:
        if not px_per_m > 0:
            raise ValueError(f"px_per_m must be positive, got {px_per_m!r}")
        return float(px_per_m)
    room = max_px - 2 * MARGIN_PX
    if room <= 0:
        raise ValueError(f"max_px must exceed {2 * MARGIN_PX}, got {max_px}")
    return room / max(world.width_m, world.height_m, 1e-9)


def image_size(world: World, px_per_m: float | None = None, max_px: int = 2000) -> tuple[int, int]:
    s = scale_for(world, px_per_m, max_px)
    # The epsilon keeps float noise (1920.0000001) from adding a pixel past max_px.
    return (int(math.ceil(world.width_m * s - 1e-6)) + 2 * MARGIN_PX,
            int(math.ceil(world.height_m * s - 1e-6)) + 2 * MARGIN_PX)


class MapCanvas:
    """A world drawn y-up at a scale, for pictures that put more on top (passages, skeletons, plans)."""

    def __init__(self, world: World, px_per_m: float | None = None, max_px: int = 2000, areas: bool = True):
        self.world = world
        self.s = scale_for(world, px_per_m, max_px)
        self.size = image_size(world, px_per_m, max_px)
        self.img = Image.new("RGB", self.size, (255, 255, 255))
        self.legend: list[tuple[str, tuple[int, int, int]]] = []
        self.small = _font(max(10, min(16, int(0.5 * self.s) + 8)))
        if areas and world.areas:
            self.rects([a.rect for a in world.areas],
                       [_AREA_FILL.get(a.kind, (200, 200, 200, 80)) for a in world.areas])
        self.draw = ImageDraw.Draw(self.img)
        xmin, ymin, _, ymax = world.bounds
        (bx0, bx1), (by0, by1) = self.px([world.bounds[0], world.bounds[2]], [ymax, ymin])
        self.draw.rectangle([float(bx0), float(by0), float(bx1), float(by1)], outline=(215, 215, 215))

    def px(self, x, y):
        xmin, _, _, ymax = self.world.bounds
        # y up: the map's ymax is the image's top row.
        return MARGIN_PX + (np.asarray(x) - xmin) * self.s, MARGIN_PX + (ymax - np.asarray(y)) * self.s

    def rects(self, rects, fills) -> None:
        """Translucent filled rectangles [x0, y0, x1, y1] in metres (fills are RGBA)."""
        overlay = Image.new("RGBA", self.size, (0, 0, 0, 0))
        od = ImageDraw.Draw(overlay)
        for (x0, y0, x1, y1), fill in zip(rects, fills):
            (ax0, ax1), (ay1, ay0) = self.px([x0, x1], [y0, y1])
            od.rectangle([float(ax0), float(ay0), float(ax1), float(ay1)], fill=tuple(fill))
        self.img = Image.alpha_composite(self.img.convert("RGBA"), overlay).convert("RGB")
        self.draw = ImageDraw.Draw(self.img)

    def walls(self, colour=_WALL) -> None:
        seg = self.world.segments
        if len(seg):
            x0, y0 = self.px(seg[:, 0], seg[:, 1])
            x1, y1 = self.px(seg[:, 2], seg[:, 3])
            line_w = max(1, int(round(0.05 * self.s)))
            for row in np.column_stack([x0, y0, x1, y1]).tolist():
                self.draw.line(row, fill=colour, width=line_w)

    def polyline(self, points, colour, width: int = 2, name: str = "") -> None:
        pts = np.asarray(list(points), dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0:
            return
        xs, ys = self.px(pts[:, 0], pts[:, 1])
        if len(pts) > 1:
            self.draw.line(list(zip(xs.tolist(), ys.tolist())), fill=colour, width=width)
        else:
            self.draw.ellipse([xs[0] - 3, ys[0] - 3, xs[0] + 3, ys[0] + 3], fill=colour)
        if name:
            self.legend.append((name, colour))

    def circles(self, circles, colour, width: int = 2) -> None:
        """Outlined circles (x, y, radius) in metres."""
        for x, y, r in circles:
            cx, cy = (float(v) for v in self.px(x, y))
            rp = max(1.0, r * self.s)
            self.draw.ellipse([cx - rp, cy - rp, cx + rp, cy + rp], outline=colour, width=width)

    def robot(self, x: float, y: float, theta: float, colour=_START) -> None:
        cx, cy = (float(v) for v in self.px(x, y))
        r = max(3.0, ROBOT_RADIUS_M * self.s)
        self.draw.ellipse([cx - r, cy - r, cx + r, cy + r], outline=colour, width=2)
        tick = max(2.0 * r, 8.0)
        # Image y points down, so a counter-clockwise heading subtracts its sine.
        self.draw.line([cx, cy, cx + tick * math.cos(theta), cy - tick * math.sin(theta)], fill=colour, width=2)

    def targets(self) -> None:
        world = self.world
        n_targets = sum(len(v) for v in world.targets.values())
        arm = min(8.0, max(3.0, 0.25 * self.s))
        for k, (name, points) in enumerate(world.targets.items()):
            colour = _LIST_COLOURS[k % len(_LIST_COLOURS)]
            for i, (tx, ty) in enumerate(points):
                cx, cy = (float(v) for v in self.px(tx, ty))
                self.draw.line([cx - arm, cy - arm, cx + arm, cy + arm], fill=colour, width=2)
                self.draw.line([cx - arm, cy + arm, cx + arm, cy - arm], fill=colour, width=2)
                if n_targets <= _NUMBER_LABELS_UP_TO:
                    self.draw.text((cx + arm + 1, cy - arm - 1), str(i + 1), fill=colour, font=self.small)
            self.legend.append((f"x {name}", colour))

    def save(self, out_path, caption: str | None = None) -> tuple[int, int]:
        """Write the PNG to `out_path` (a path, or a binary file such as `io.BytesIO`)."""
        world = self.world
        title = _font(18)
        caption = caption or (f"{world.name}   {world.width_m:.1f} m x {world.height_m:.1f} m   "
                              f"{len(world.segments)} segments")
        self.draw.text((MARGIN_PX, 8), caption, fill=(0, 0, 0), font=title)
        x_text = MARGIN_PX + self.draw.textlength(caption, font=title) + 20
        for label, colour in self.legend:
            self.draw.text((x_text, 11), label, fill=colour, font=self.small)
            x_text += self.draw.textlength(label, font=self.small) + 12
        _scale_bar(self.draw, self.s, self.size[1], self.small)
        self.img.save(out_path if hasattr(out_path, "write") else Path(out_path), format="PNG")
        return self.size


def render_png(world: World, out_path: str | Path, px_per_m: float | None = None, max_px: int = 2000,
               extra: Mapping[str, Iterable[tuple[float, float]]] | None = None) -> tuple[int, int]:
    """Draw `world` to a PNG at `out_path`; returns the image's (width, height) in pixels.

    `extra`: optional named paths, each a sequence of (x, y) metres (a robot's trajectory, a
    plan), drawn as polylines and listed under the title.
    """
    canvas = MapCanvas(world, px_per_m, max_px)
    canvas.walls()
    canvas.targets()
    for k, (name, points) in enumerate((extra or {}).items()):
        canvas.polyline(points, _LIST_COLOURS[(k + len(world.targets)) % len(_LIST_COLOURS)], name=f"- {name}")
    canvas.robot(world.start.x, world.start.y, world.start.theta)
    return canvas.save(out_path)


def _scale_bar(draw: ImageDraw.ImageDraw, s: float, height: int, font) -> None:
    """A bar of a round length (1, 2 or 5 x 10^k metres) about 120 px long."""
    target_m = 120.0 / s
    exp = math.floor(math.log10(target_m))
    length_m = min((m * 10 ** exp for m in (1, 2, 5, 10)), key=lambda v: abs(v - target_m))
    x0, y = MARGIN_PX, height - MARGIN_PX / 2
    x1 = x0 + length_m * s
    draw.line([x0, y, x1, y], fill=(0, 0, 0), width=3)
    for xe in (x0, x1):
        draw.line([xe, y - 5, xe, y + 5], fill=(0, 0, 0), width=2)
    draw.text((x1 + 8, y - 8), f"{length_m:g} m", fill=(0, 0, 0), font=font)


def world_info(world: World, resolution: float = 0.1) -> dict:
    """Summary numbers of a world; `free_area_m2` is the floor reachable from the start on a
    `resolution` grid (worlds.raster.free_area_m2)."""
    return {
        "name": world.name,
        "width_m": round(world.width_m, 3),
        "height_m": round(world.height_m, 3),
        "segments": int(len(world.segments)),
        "free_area_m2": round(free_area_m2(world, resolution), 2),
        "start": [world.start.x, world.start.y, world.start.theta],
        "targets": {name: len(points) for name, points in world.targets.items()},
        "source": world.source,
    }
