"""Figures of an experiment, drawn with Pillow: success per target index (over runs)."""

from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageDraw

COLOURS = {"semaforr": (30, 110, 200), "semaforr-a": (220, 110, 30)}
NAMES = {"semaforr": "SemaFORR", "semaforr-a": "SemaFORR-A"}


def success_by_target(runs: list[dict]) -> dict[str, list[float]]:
    """Per navigator, the share of runs that reached the k-th entry of their task, for each k."""
    out: dict[str, list[float]] = {}
    for nav in NAMES:
        mine = [r for r in runs if r["navigator"] == nav]
        n = max((len(r["per_target"]) for r in mine), default=0)
        out[nav] = [sum(r["per_target"][k]["reached"] for r in mine if k < len(r["per_target"])) /
                    max(1, sum(k < len(r["per_target"]) for r in mine)) for k in range(n)]
    return out


def line_chart(series: dict[str, list[float]], path: Path, title: str, xlabel: str, ylabel: str,
               size: tuple[int, int] = (900, 420)) -> None:
    w, h = size
    left, right, top, bottom = 70, 20, 40, 50
    img = Image.new("RGB", size, "white")
    d = ImageDraw.Draw(img)
    d.text((left, 12), title, fill="black")
    d.rectangle([left, top, w - right, h - bottom], outline=(90, 90, 90))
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
