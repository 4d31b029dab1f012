"""How long to explore: one experiment per exploration length, SemaFORR-A's runs shared.

`semaforr experiment WORLD --tasks ... --explore-minutes 5 10 20 --out DIR` runs one experiment
per length in `DIR/explore-<M>min/` (each a complete experiment with its own tables) and
summarises them in `DIR/exploration.md`, `exploration.csv` and `exploration.png`: for each
length, SemaFORR's travel on the tasks, its exploration and the two together, against
SemaFORR-A's travel, paired run by run. SemaFORR-A does not explore, so its runs do not depend
on the length: they are run once, in the first length's folder, and copied into the others
before those run (a test checks that a copy is the run a fresh one would be).

Pure but for reading and writing the folder's files: the rows come from the run files alone,
so the same run files give the same summary.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

from .report import figure, paired_p, runs_by_group, summary

SWEEP_FILE = "sweep.json"
A_NAVIGATOR = "semaforr-a"


def folder_of(out_dir: Path, minutes: float) -> Path:
    return Path(out_dir) / f"explore-{minutes:g}min"


def share_ablated_runs(source: Path, target: Path) -> int:
    """Copy SemaFORR-A's finished run files from one length's folder to another's (those the
    target lacks), each with its picture when it has one; how many runs were copied."""
    (target / "runs").mkdir(parents=True, exist_ok=True)
    n = 0
    for f in sorted((source / "runs").glob(f"{A_NAVIGATOR}--*.json")):
        dest = target / "runs" / f.name
        if not dest.exists():
            if f.with_suffix(".png").exists():  # the picture first: a run's JSON means it is complete
                shutil.copyfile(f.with_suffix(".png"), dest.with_suffix(".png"))
            shutil.copyfile(f, dest)
            n += 1
    return n


def _pairs_faster(runs: list[dict]) -> tuple[int, int]:
    """Runs where SemaFORR's travel with exploration is below SemaFORR-A's, of the pairs."""
    a = {(r["task"], r["repeat"]): figure(r, "total_time_s") for r in runs if r["navigator"] == A_NAVIGATOR}
    s = [(figure(r, "total_time_s"), a[(r["task"], r["repeat"])])
         for r in runs if r["navigator"] == "semaforr" and (r["task"], r["repeat"]) in a]
    return sum(x < y for x, y in s), len(s)


def _reached(runs: list[dict], navigator: str) -> tuple[int, int]:
    """Targets reached of those the true map says the body can reach (all, for unscored runs)."""
    mine = [r for r in runs if r["navigator"] == navigator]
    got = sum(r.get("reached_of_reachable", r["targets_reached"]) for r in mine)
    of = sum(r.get("targets_reachable", r["targets_total"]) for r in mine)
    return got, of


def sweep_rows(by_length: list[tuple[float, list[dict]]]) -> list[dict]:
    """One row per exploration length, from that length's run files."""
    rows = []
    for minutes, runs in by_length:
        faster, pairs = _pairs_faster(runs)
        row = {"minutes": minutes, "pairs": pairs, "semaforr_faster": faster,
               "p_total": paired_p(runs, "total_time_s"),
               "reached": _reached(runs, "semaforr"), "reached_a": _reached(runs, A_NAVIGATOR)}
        for key, name in (("travel_time_s", "tasks"), ("exploration_time_s", "exploration"),
                          ("total_time_s", "total"), ("spl", "spl"), ("coverage_initial_pct", "coverage")):
            row[name] = summary(runs, "semaforr", key)[0]
            row[name + "_a"] = summary(runs, A_NAVIGATOR, key)[0]
        rows.append(row)
    return rows


def _num(v: float, fmt: str = ",.0f") -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def sweep_markdown(world: str, profile: str, rows: list[dict]) -> str:
    lines = [f"# {world}: how long to explore (profile {profile})", "",
             "Each row is one experiment (`explore-<M>min/`); SemaFORR explores for at most M simulated "
             "minutes, SemaFORR-A not at all (its runs are shared by every row). Means over runs, seconds "
             "of simulated travel. p: Wilcoxon signed-rank test on runs paired by task and repetition, of "
             "SemaFORR's travel with exploration against SemaFORR-A's travel.", "",
             "| explore at most (min) | coverage after exploration (%) | SemaFORR reached | SemaFORR-A reached | "
             "SemaFORR tasks (s) | exploration (s) | SemaFORR with exploration (s) | SemaFORR-A (s) | "
             "SemaFORR faster in | p | SPL SemaFORR / SemaFORR-A |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        (got, of), (got_a, of_a) = r["reached"], r["reached_a"]
        p = r["p_total"]
        better = not math.isnan(p) and p < 0.05
        total = _num(r["total"])
        lines.append(f"| {r['minutes']:g} | {_num(r['coverage'], '.2f')} | {got:,} of {of:,} | {got_a:,} of {of_a:,} | {_num(r['tasks'])} | "
                     f"{_num(r['exploration'])} | {f'**{total}**' if better and r['total'] < r['total_a'] else total} | "
                     f"{_num(r['total_a'])} | {r['semaforr_faster']} of {r['pairs']} | "
                     f"{'-' if math.isnan(p) else f'{p:.3g}'} | {_num(r['spl'], '.2f')} / {_num(r['spl_a'], '.2f')} |")
    return "\n".join(lines) + "\n"


def sweep_figure(world: str, rows: list[dict], path: Path, size: tuple[int, int] = (900, 420)) -> None:
    """Travel against the exploration length: SemaFORR with exploration and on the tasks alone
    (points joined), SemaFORR-A as a level line."""
    from .figures import COLOURS, _frame, legend_low

    img, d, (w, h, left, right, top, bottom) = _frame(size, f"{world}: travel time against how long SemaFORR "
                                                      "explored (means over runs)")
    xs = [r["minutes"] for r in rows]
    ys = [v for r in rows for v in (r["total"], r["tasks"], r["total_a"]) if not math.isnan(v)]
    x0, x1 = 0.0, max(xs) * 1.05
    y1 = max(ys) * 1.1 if ys else 1.0

    def at(x: float, y: float) -> tuple[float, float]:
        return left + (w - left - right) * (x - x0) / (x1 - x0), h - bottom - (h - top - bottom) * y / y1

    for k in range(11):
        y = h - bottom - (h - top - bottom) * k / 10
        d.line([left, y, w - right, y], fill=(225, 225, 225))
        d.text((left - 55, y - 6), f"{y1 * k / 10:,.0f}", fill="black")
    for m in xs:
        x, _ = at(m, 0.0)
        d.text((x - 8, h - bottom + 6), f"{m:g}", fill="black")
    d.text((w // 2 - 120, h - 22), "exploration time limit (simulated minutes)", fill="black")
    d.text((6, top - 18), "travel (s)", fill="black")
    light = tuple(int(255 - 0.45 * (255 - c)) for c in COLOURS["semaforr"])
    legend = [("SemaFORR-A (does not explore)", COLOURS[A_NAVIGATOR])]
    a = [r["total_a"] for r in rows if not math.isnan(r["total_a"])]
    if a:  # first, so that SemaFORR's points are drawn over it where they meet
        _, y = at(0.0, sum(a) / len(a))
        d.line([left, y, w - right, y], fill=COLOURS[A_NAVIGATOR], width=2)
    series = [("SemaFORR, tasks only", [r["tasks"] for r in rows], light),
              ("SemaFORR, tasks and exploration", [r["total"] for r in rows], COLOURS["semaforr"])]
    for name, values, colour in series:
        pts = [at(m, v) for m, v in zip(xs, values) if not math.isnan(v)]
        if len(pts) > 1:
            d.line(pts, fill=colour, width=2)
        for x, y in pts:
            d.ellipse([x - 4, y - 4, x + 4, y + 4], fill=colour)
        legend.append((name, colour))
    legend_low(d, left, h, bottom, list(reversed(legend)))  # low in the frame, where travel never is
    img.save(path)


def write_sweep(out_dir: Path) -> dict:
    """The summary of a sweep folder (`sweep.json` names its lengths) from its run files."""
    out_dir = Path(out_dir)
    meta = json.loads((out_dir / SWEEP_FILE).read_text())
    by_length, profile = runs_by_group([(float(m), folder_of(out_dir, float(m))) for m in sorted(meta["explore_minutes"])],
                                       f"{out_dir}: no run files under explore-*min/runs")
    rows = sweep_rows(by_length)
    world = meta.get("world", "?")
    (out_dir / "exploration.md").write_text(sweep_markdown(world, profile, rows))
    with open(out_dir / "exploration.csv", "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["explore_minutes", "semaforr_reached", "semaforr_reachable", "semaforr_a_reached",
                     "semaforr_a_reachable", "semaforr_tasks_s", "semaforr_exploration_s", "semaforr_total_s",
                     "semaforr_a_total_s", "semaforr_faster_runs", "pairs", "p_total", "semaforr_spl", "semaforr_a_spl",
                     "semaforr_coverage_after_exploration_pct"])
        for r in rows:
            wr.writerow([f"{r['minutes']:g}", *r["reached"], *r["reached_a"], f"{r['tasks']:.3f}",
                         f"{r['exploration']:.3f}", f"{r['total']:.3f}", f"{r['total_a']:.3f}", r["semaforr_faster"],
                         r["pairs"], f"{r['p_total']:.6g}", f"{r['spl']:.4f}", f"{r['spl_a']:.4f}",
                         f"{r['coverage']:.4f}"])
    sweep_figure(world, rows, out_dir / "exploration.png")
    return {"sweep": [str(out_dir / n) for n in ("exploration.md", "exploration.csv", "exploration.png")],
            "lengths": [r["minutes"] for r in rows]}
