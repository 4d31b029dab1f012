"""One setting at several values: an experiment each, and the paper's claims side by side.

`semaforr experiment WORLD --tasks ... --vary robot.body_width_m=0.2,0.4,0.8 --out DIR` runs one
complete experiment per value in `DIR/<key>=<value>/` (each with its own tables and figures, both
navigators run at every value) and summarises them in `DIR/varied.md`, `varied.csv` and
`varied.png`: for each value, the paper's four claims about SemaFORR against SemaFORR-A (Tables 2
and 3): success, how far SemaFORR-A falls behind, the share of decisions left to the tier-3 vote,
and travel with exploration, each with its Wilcoxon p on runs paired by task and repetition.

Pure but for reading and writing the folder's files: the rows come from the run files alone,
so the same run files give the same summary.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from .report import paired_p, runs_by_group, summary

VARY_FILE = "vary.json"
A_NAVIGATOR = "semaforr-a"
# (run figure, column): success, the vote's share, travel with exploration
CLAIMS = [("success_pct", "success (%)"), ("heuristic_pct", "decided by the vote (%)"),
          ("total_time_s", "travel with exploration (s)")]


def parse_vary(text: str) -> tuple[str, list[str]]:
    """`KEY=V1,V2,...` -> (key, values); ValueError with what is wrong."""
    key, sep, rest = text.partition("=")
    values = [v.strip() for v in rest.split(",")] if sep else []
    if not key.strip() or not values or any(not v for v in values):
        raise ValueError(f"expected KEY=V1,V2,... (e.g. robot.body_width_m=0.2,0.4), got {text!r}")
    if len(set(values)) < len(values):
        raise ValueError(f"a value is given twice in {text!r}")
    return key.strip(), values


def folder_of(out_dir: Path, key: str, value: str) -> Path:
    return Path(out_dir) / f"{key}={value}"


def vary_rows(by_value: list[tuple[str, list[dict]]]) -> list[dict]:
    """One row per value, from that value's run files."""
    rows = []
    for value, runs in by_value:
        row = {"value": value, "pairs": min(sum(r["navigator"] == n for r in runs) for n in ("semaforr", A_NAVIGATOR))}
        for key, _ in CLAIMS:
            row[key] = summary(runs, "semaforr", key)[0]
            row[key + "_a"] = summary(runs, A_NAVIGATOR, key)[0]
            row["p_" + key] = paired_p(runs, key)
        row["gap"] = row["success_pct"] - row["success_pct_a"]
        rows.append(row)
    return rows


def _num(v: float, fmt: str) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def _p(p: float) -> str:
    return "-" if math.isnan(p) else f"{p:.3g}"


def vary_markdown(world: str, profile: str, key: str, rows: list[dict]) -> str:
    lines = [f"# {world}: `{key}` varied (profile {profile})", "",
             f"Each row is one experiment (`{key}=<value>/`, its own tables there), both navigators at that "
             "value. Means over runs. gap: SemaFORR's success less SemaFORR-A's, in points. p: Wilcoxon "
             "signed-rank test on runs paired by task and repetition. The paper (GCWorld): success 70.60% "
             "against 46.17%, the vote 49% against 63.8%, travel with exploration 6,693 s against 8,216 s.", "",
             f"| {key} | runs a navigator | SemaFORR success (%) | SemaFORR-A success (%) | gap (points) | p | "
             "decided by the vote, SemaFORR / SemaFORR-A (%) | p | travel with exploration, SemaFORR / "
             "SemaFORR-A (s) | p |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['value']} | {r['pairs']} | {_num(r['success_pct'], '.2f')} | "
                     f"{_num(r['success_pct_a'], '.2f')} | {_num(r['gap'], '+.2f')} | {_p(r['p_success_pct'])} | "
                     f"{_num(r['heuristic_pct'], '.2f')} / {_num(r['heuristic_pct_a'], '.2f')} | "
                     f"{_p(r['p_heuristic_pct'])} | {_num(r['total_time_s'], ',.0f')} / "
                     f"{_num(r['total_time_s_a'], ',.0f')} | {_p(r['p_total_time_s'])} |")
    return "\n".join(lines) + "\n"


def vary_figure(world: str, key: str, rows: list[dict], path: Path, size: tuple[int, int] = (900, 420)) -> None:
    """Both navigators' success against the value (in the order given), the paper's as level lines."""
    from .figures import COLOURS, NAMES, _frame, legend_low
    from .paper import PAPER_GCWORLD

    name = Path(world).stem if "/" in world else world
    img, d, (w, h, left, right, top, bottom) = _frame(size, f"{name}: success against {key} (means over runs)")
    n = len(rows)

    def at(k: float, y: float) -> tuple[float, float]:
        return (left + (w - left - right) * (k + 0.5) / max(n, 1),
                h - bottom - (h - top - bottom) * y / 100.0)

    for k in range(11):
        _, y = at(0, 10.0 * k)
        d.line([left, y, w - right, y], fill=(225, 225, 225))
        d.text((left - 30, y - 6), f"{10 * k}", fill="black")
    for k, r in enumerate(rows):
        x, _ = at(k, 0.0)
        d.text((x - 3 * len(r["value"]), h - bottom + 6), r["value"], fill="black")
    d.text((w // 2 - 4 * len(key), h - 22), key, fill="black")
    d.text((6, top - 18), "success (%)", fill="black")
    legend = []
    for nav, suffix in (("semaforr", ""), (A_NAVIGATOR, "_a")):
        colour = COLOURS[nav]
        paper = PAPER_GCWORLD[nav].get("success_rate")
        if paper is not None:  # the paper's figure, a thin level line
            _, y = at(0, 100.0 * paper if paper <= 1 else paper)
            for x0 in range(left, w - right, 12):
                d.line([x0, y, min(x0 + 6, w - right), y], fill=colour, width=1)
        pts = [at(k, r["success_pct" + suffix]) for k, r in enumerate(rows) if not math.isnan(r["success_pct" + suffix])]
        if len(pts) > 1:
            d.line(pts, fill=colour, width=2)
        for x, y in pts:
            d.ellipse([x - 4, y - 4, x + 4, y + 4], fill=colour)
        legend.append((f"{NAMES[nav]} (dashed: the paper's GCWorld figure)", colour))
    legend_low(d, left, h, bottom, legend)
    img.save(path)


def write_vary(out_dir: Path) -> dict:
    """The summary of a varied folder (`vary.json` names the key and its values) from its run files."""
    out_dir = Path(out_dir)
    meta = json.loads((out_dir / VARY_FILE).read_text())
    key = meta["key"]
    by_value, profile = runs_by_group([(v, folder_of(out_dir, key, v)) for v in meta["values"]],
                                      f"{out_dir}: no run files under {key}=*/runs")
    rows = vary_rows(by_value)
    world = meta.get("world", "?")
    (out_dir / "varied.md").write_text(vary_markdown(world, profile, key, rows))
    with open(out_dir / "varied.csv", "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow([key, "runs", *[f"{nav}_{k}" for k, _ in CLAIMS for nav in ("semaforr", "semaforr_a")],
                     "gap_points", *[f"p_{k}" for k, _ in CLAIMS]])
        for r in rows:
            wr.writerow([r["value"], r["pairs"], *[f"{r[k + s]:.4f}" for k, _ in CLAIMS for s in ("", "_a")],
                         f"{r['gap']:.4f}", *[f"{r['p_' + k]:.6g}" for k, _ in CLAIMS]])
    vary_figure(world, key, rows, out_dir / "varied.png")
    return {"varied": [str(out_dir / n) for n in ("varied.md", "varied.csv", "varied.png")],
            "values": [r["value"] for r in rows]}
