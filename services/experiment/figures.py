"""Figures of an experiment, drawn with Pillow: success per target index (over runs)."""

from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageDraw

COLOURS = {"semaforr": (30, 110, 200), "semaforr-a": (220, 110, 30)}
NAMES = {"semaforr": "SemaFORR", "semaforr-a": "SemaFORR-A"}


def _frame(size: tuple[int, int], title: str):
    """A white chart with its title and plot frame: (image, drawing, (w, h, left, right, top, bottom))."""
    w, h = size
    left, right, top, bottom = 70, 20, 40, 50
    img = Image.new("RGB", size, "white")
    d = ImageDraw.Draw(img)
    d.text((left, 12), title, fill="black")
    d.rectangle([left, top, w - right, h - bottom], outline=(90, 90, 90))
    return img, d, (w, h, left, right, top, bottom)


def legend_low(d, left: int, h: int, bottom: int, entries: list[tuple[str, tuple]]) -> None:
    """A legend in the frame's lower left: the first entry lowest."""
    for i, (name, colour) in enumerate(entries):
        y = h - bottom - 20 - 16 * i
        d.line([left + 12, y + 6, left + 32, y + 6], fill=colour, width=3)
        d.text((left + 40, y), name, fill=colour)


def success_by_target(runs: list[dict]) -> dict[str, list[float]]:
    """Per navigator, the share of runs that reached the k-th entry of their task, for each k."""
    out: dict[str, list[float]] = {}
    for nav in NAMES:
        mine = [r for r in runs if r["navigator"] == nav]
        n = max((len(r["per_target"]) for r in mine), default=0)
        out[nav] = [sum(r["per_target"][k]["reached"] for r in mine if k < len(r["per_target"])) /
                    max(1, sum(k < len(r["per_target"]) for r in mine)) for k in range(n)]
    return out


def time_by_target(runs: list[dict]) -> dict[str, list[list[tuple[float, float]]]]:
    """Per navigator, one line: the mean travel time (s) spent before the k-th entry of the task
    and on it, exploration included (at k = 0, before the first target: SemaFORR's exploring), over
    the runs that have that entry. Where SemaFORR's line ends below SemaFORR-A's, exploring paid."""
    out: dict[str, list[list[tuple[float, float]]]] = {}
    for nav in NAMES:
        mine = [r for r in runs if r["navigator"] == nav]
        if not mine:
            out[nav] = []
            continue
        n = max(len(r["per_target"]) for r in mine)
        total = sum(r["exploration_time_s"] for r in mine) / len(mine)
        line = [(0.0, total)]
        for k in range(n):
            times = [r["per_target"][k]["time_s"] for r in mine if k < len(r["per_target"])]
            total += sum(times) / len(times)
            line.append((float(k + 1), total))
        out[nav] = [line]
    return out


def line_chart(series: dict[str, list[float]], path: Path, title: str, xlabel: str, ylabel: str,
               size: tuple[int, int] = (900, 420)) -> None:
    img, d, (w, h, left, right, top, bottom) = _frame(size, title)
    n = max((len(v) for v in series.values()), default=1)
    for k in range(0, 11):  # y grid, 0 to 1
        y = h - bottom - (h - top - bottom) * k / 10
        d.line([left, y, w - right, y], fill=(225, 225, 225))
        d.text((left - 40, y - 6), f"{k / 10:.1f}", fill="black")
    for k in range(0, n, max(1, n // 10)):
        x = left + (w - left - right) * k / max(1, n - 1)
        d.text((x - 4, h - bottom + 6), str(k), fill="black")
    d.text((w // 2 - 40, h - 22), xlabel, fill="black")
    d.text((6, top - 18), ylabel, fill="black")
    for i, (name, values) in enumerate(series.items()):
        colour = COLOURS.get(name, (0, 0, 0))
        pts = [(left + (w - left - right) * k / max(1, n - 1), h - bottom - (h - top - bottom) * v)
               for k, v in enumerate(values)]
        if len(pts) > 1:
            d.line(pts, fill=colour, width=2)
        for x, y in pts:
            d.ellipse([x - 3, y - 3, x + 3, y + 3], fill=colour)
        d.text((w - right - 150, top + 8 + 16 * i), NAMES.get(name, name), fill=colour)
    img.save(path)


def _tick(v: float) -> str:
    """An axis label: whole numbers with thousands separators from 1,000 on, else 3 digits."""
    return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.3g}"


def xy_chart(series: dict[str, list[list[tuple[float, float]]]], path: Path, title: str, xlabel: str,
             ylabel: str, size: tuple[int, int] = (900, 420)) -> None:
    """One polyline per run (x, y), coloured by navigator; axes from the data (y from 0)."""
    img, d, (w, h, left, right, top, bottom) = _frame(size, title)
    pts_all = [p for lines in series.values() for line in lines for p in line]
    x1 = max((p[0] for p in pts_all), default=1.0) or 1.0
    y1 = max((p[1] for p in pts_all), default=1.0) or 1.0
    y1 *= 1.1

    def at(x: float, y: float) -> tuple[float, float]:
        return left + (w - left - right) * x / x1, h - bottom - (h - top - bottom) * y / y1

    for k in range(0, 11):
        y = h - bottom - (h - top - bottom) * k / 10
        d.line([left, y, w - right, y], fill=(225, 225, 225))
        d.text((left - 50, y - 6), _tick(y1 * k / 10), fill="black")
    for k in range(0, 11):
        x = left + (w - left - right) * k / 10
        d.text((x - 8, h - bottom + 6), _tick(x1 * k / 10), fill="black")
    d.text((w // 2 - 60, h - 22), xlabel, fill="black")
    d.text((6, top - 18), ylabel, fill="black")
    for i, (name, lines) in enumerate(series.items()):
        colour = COLOURS.get(name, (0, 0, 0))
        for line in lines:
            if len(line) > 1:
                d.line([at(*p) for p in line], fill=colour, width=1)
        d.text((w - right - 150, top + 8 + 16 * i), NAMES.get(name, name), fill=colour)
    img.save(path)


class FloorCanvas:
    """A floor drawn to scale (y up), walls in grey: the base of the map figures."""

    def __init__(self, bounds, segments=None, px_per_m: float | None = None, max_px: int = 1400):
        x0, y0, x1, y1 = (float(v) for v in bounds)
        self.x0, self.y0, self.y1 = x0, y0, y1
        self.s = px_per_m or max(2.0, min(20.0, max_px / max(1e-9, max(x1 - x0, y1 - y0))))
        self.pad = 30
        size = (int((x1 - x0) * self.s) + 2 * self.pad, int((y1 - y0) * self.s) + 2 * self.pad + 20)
        self.img = Image.new("RGB", size, "white")
        self.d = ImageDraw.Draw(self.img)
        self.segments = segments

    def xy(self, x: float, y: float) -> tuple[float, float]:
        return self.pad + (x - self.x0) * self.s, self.pad + 20 + (self.y1 - y) * self.s

    def walls(self, colour=(70, 70, 70)) -> None:
        if self.segments is None:
            return
        for a, b, c, e in self.segments:
            self.d.line([self.xy(a, b), self.xy(c, e)], fill=colour, width=1)

    def cells(self, share, shape, cell_m: float = 1.0, colour=(30, 110, 200)) -> None:
        """Shade cells by `share` in [0, 1]; the grid is indexed [x, y] from the floor's lower
        corner, as the explorer's passage grid is."""
        import numpy as np

        share = np.asarray(share, dtype=float).reshape(shape)
        for i, j in zip(*np.nonzero(share > 0)):
            v = float(min(1.0, share[i, j]))
            fill = tuple(int(255 - v * (255 - k)) for k in colour)
            x, y = self.x0 + i * cell_m, self.y0 + j * cell_m
            (ax, ay), (bx, by) = self.xy(x, y + cell_m), self.xy(x + cell_m, y)
            self.d.rectangle([ax, ay, bx, by], fill=fill)

    def title(self, text: str) -> None:
        self.d.text((self.pad, 8), text, fill="black")

    def save(self, path: Path) -> None:
        self.img.save(path)


def coverage_heat_map(runs: list[dict], path: Path, title: str, bounds, segments=None) -> bool:
    """The paper's Figure 6: per 1 m cell, the share of SemaFORR runs whose skeleton after
    exploration covers it. False when no run carries its model."""
    import numpy as np

    mine = [r for r in runs if r["navigator"] == "semaforr" and r.get("model_initial")]
    if not mine:
        return False
    shape = tuple(mine[0]["model_initial"]["cells_shape"])
    share = np.zeros(int(np.prod(shape)))
    for r in mine:
        share[np.asarray(r["model_initial"]["covered_cells"], dtype=np.int64)] += 1.0 / len(mine)
    cv = FloorCanvas(bounds, segments)
    cv.cells(share, shape)
    cv.walls()
    cv.title(f"{title} ({len(mine)} runs; darker = covered in more runs)")
    cv.save(path)
    return True


def skeleton_map(run: dict, path: Path, title: str, bounds, segments=None) -> None:
    """The paper's Figure 4: one skeleton after exploration, regions as circles, edges as lines."""
    model = run["model_initial"] if run.get("model_initial", {}).get("regions") else run["model_final"]
    cv = FloorCanvas(bounds, segments)
    cv.walls(colour=(150, 150, 150))
    regions = model["regions"]
    for a, b, ax, ay, bx, by in model["edges"]:
        (ca, cb) = regions[a][:2], regions[b][:2]
        cv.d.line([cv.xy(*ca), cv.xy(ax, ay), cv.xy(bx, by), cv.xy(*cb)], fill=(200, 60, 60), width=1)
    for x, y, rad in regions:
        (px, py) = cv.xy(x, y)
        cv.d.ellipse([px - rad * cv.s, py - rad * cv.s, px + rad * cv.s, py + rad * cv.s], outline=(30, 110, 200))
    cv.title(f"{title}: {len(regions)} regions, {len(model['edges'])} edges")
    cv.save(path)


def plan_map(run: dict, path: Path, title: str, bounds, segments=None) -> bool:
    """The paper's Figure 5: one plan's waypoints from the robot to a target, on the skeleton."""
    plans = [t for t in run["per_target"] if len(t.get("waypoints", [])) >= 4]
    if not plans:
        return False
    t = max(plans[:10], key=lambda t: len(t["waypoints"]))
    cv = FloorCanvas(bounds, segments)
    cv.walls(colour=(150, 150, 150))
    for x, y, rad in run["model_initial"]["regions"] if run.get("model_initial") else []:
        (px, py) = cv.xy(x, y)
        cv.d.ellipse([px - rad * cv.s, py - rad * cv.s, px + rad * cv.s, py + rad * cv.s], outline=(190, 210, 235))
    pts = [cv.xy(*p) for p in t["waypoints"]]
    cv.d.line(pts, fill=(200, 60, 60), width=2)
    for px, py in pts:
        cv.d.ellipse([px - 3, py - 3, px + 3, py + 3], fill=(200, 60, 60))
    for (x, y), colour in ((t["start"], (0, 150, 0)), (t["target"], (0, 0, 0))):
        px, py = cv.xy(x, y)
        cv.d.rectangle([px - 5, py - 5, px + 5, py + 5], outline=colour, width=2)
    cv.title(f"{title}: {len(t['waypoints'])} waypoints from {tuple(t['start'])} (green) to "
             f"{tuple(t['target'])} (black)")
    cv.save(path)
    return True
