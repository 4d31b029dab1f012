"""`semaforr report DIR`: the paper's Tables 2 and 3 (and more) from an experiment's run files.

Everything here is recomputed from `DIR/runs/*.json`, so the same run files give the same
tables. Means with the sample standard deviation over runs. Significance between SemaFORR and
SemaFORR-A: the Wilcoxon signed-rank test on runs paired by task and repetition (the two
navigators meet the same targets with the same seed; the test assumes no normal distribution,
which 25 runs cannot show); p < 0.05 is bold, as in the paper. The figures (PNG) are drawn from
the run files too; the map figures also read the world's walls when the world is at hand.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .paper import PAPER_GCWORLD, SOURCE

ALPHA = 0.05
NAMES = {"semaforr": "SemaFORR", "semaforr-a": "SemaFORR-A"}


def load_runs(out_dir: Path) -> list[dict]:
    runs = []
    for f in sorted((Path(out_dir) / "runs").glob("*.json")):
        runs.append(json.loads(f.read_text()))
    return runs


def runs_by_group(folders, missing: str) -> tuple[list, str]:
    """[(group, runs)] for each (group, folder) that holds run files, and the profiles they were
    run under; `missing` is the error when none does (a sweep's lengths, a varied setting's values)."""
    by = [(g, load_runs(folder)) for g, folder in folders]
    by = [(g, runs) for g, runs in by if runs]
    if not by:
        raise FileNotFoundError(missing)
    return by, ", ".join(sorted({r.get("profile", "default") for _, runs in by for r in runs}))


def figure(run: dict, key: str) -> float:
    if key == "success_pct":
        return 100.0 * run["success_rate"]
    if key == "success_reachable_pct":
        return 100.0 * run["success_rate_reachable"] if "success_rate_reachable" in run else math.nan
    if key in ("coverage_initial_pct", "coverage_final_pct"):
        return 100.0 * run[key[:-4]]
    if key == "total_time_s":
        return run["travel_time_s"] + run["exploration_time_s"]
    if key == "total_distance_m":
        return run["distance_m"] + run["exploration_distance_m"]
    if key == "unreached_time_pct":
        return 100.0 * (1.0 - run["travel_time_reached_s"] / run["travel_time_s"]) \
            if run.get("travel_time_reached_s") is not None and run["travel_time_s"] > 0 else math.nan
    if key in ("travel_time_reached_s", "distance_reached_m", "false_give_ups", "given_up_early", "retraces"):
        return float(run[key]) if run.get(key) is not None else math.nan
    if key == "spl":
        return float(run["spl"]) if run.get("spl") is not None else math.nan
    if key == "decision_ms":
        return float(run["decision_ms"]["median"])
    if key == "heuristic_pct":
        return 100.0 * run["heuristic_fraction"]
    if key == "planning_ms":
        return 1000.0 * run["planning_time_s"]
    if key in ("vertices", "edges"):
        return float(run["skeleton"][key])
    return float(run[key])


def paired_p(runs: list[dict], key: str) -> float:
    """Wilcoxon signed-rank p between the navigators over runs paired by (task, repeat)."""
    by = {(r["navigator"], r["task"], r["repeat"]): figure(r, key) for r in runs}
    pairs = [(by[("semaforr", t, k)], by[("semaforr-a", t, k)]) for (n, t, k) in by
             if n == "semaforr" and ("semaforr-a", t, k) in by]
    pairs = [(a, b) for a, b in pairs if not (math.isnan(a) or math.isnan(b))]
    if len(pairs) < 2:
        return math.nan
    a, b = np.array(pairs).T
    if np.allclose(a, b):
        return 1.0
    from scipy import stats  # 30 MB of modules: not held by an experiment's main process while it runs

    return float(stats.wilcoxon(a, b, zero_method="zsplit").pvalue)


def summary(runs: list[dict], navigator: str, key: str) -> tuple[float, float, int]:
    vals = [figure(r, key) for r in runs if r["navigator"] == navigator]
    vals = [v for v in vals if not math.isnan(v)]
    if not vals:
        return math.nan, math.nan, 0
    return float(np.mean(vals)), float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0, len(vals)


ROWS2 = [("success_pct", "Success rate (%)"), ("success_reachable_pct", "Success over reachable (%)"),
         ("spl", "SPL over reachable targets (0-1)"),
         ("coverage_initial_pct", "Initial coverage (%)"), ("coverage_final_pct", "Final coverage (%)")]
ROWS3 = [("travel_time_s", "Travel time (s), tasks only"), ("distance_m", "Distance (m), tasks only"),
         ("total_time_s", "Travel time (s), tasks and exploration"),
         ("total_distance_m", "Distance (m), tasks and exploration"),
         ("travel_time_reached_s", "Travel time (s), reached targets only"),
         ("distance_reached_m", "Distance (m), reached targets only"),
         ("unreached_time_pct", "Travel time on targets left unreached (%)")]
ROWS_MORE = [("heuristic_pct", "Decisions by the tier-3 vote (%)"), ("planning_ms", "Planning per plan (ms)"),
             ("vertices", "Skeleton vertices"), ("edges", "Skeleton edges"), ("collisions", "Collisions"),
             ("given_up_early", "Targets given up before the action budget"),
             ("false_give_ups", "False give-ups (given up, but reachable on the true map)"),
             ("retraces", "Stalls retraced"),
             ("decision_ms", "Decision time, median (ms; this machine)"),
             ("wall_time_s", "Wall time per run (s; this machine)")]
PAPER_KEYS = {"success_pct": "success_rate", "coverage_initial_pct": "coverage_initial",
              "coverage_final_pct": "coverage_final", "travel_time_s": "travel_time_s", "distance_m": "distance_m",
              "total_time_s": "total_time_s", "total_distance_m": "total_distance_m"}


def table(runs: list[dict], rows) -> list[dict]:
    out = []
    for key, label in rows:
        row = {"figure": label, "key": key, "p": paired_p(runs, key)}
        for nav in ("semaforr-a", "semaforr"):
            m, s, n = summary(runs, nav, key)
            row[nav] = (m, s, n)
            pk = PAPER_KEYS.get(key)
            row[f"paper {nav}"] = PAPER_GCWORLD[nav].get(pk, math.nan) if pk else math.nan
        out.append(row)
    return out


def _cell(m: float, s: float, bold: bool) -> str:
    if math.isnan(m):
        return "-"
    text = f"{m:,.2f} ± {s:,.2f}"
    return f"**{text}**" if bold else text


def profiles(runs: list[dict]) -> str:
    """The profile(s) the runs were made under (`--profile`; runs from before profiles: default)."""
    return ", ".join(sorted({r.get("profile", "default") for r in runs}))


def advisor_rows(runs: list[dict]) -> list[dict]:
    """Which advisor decided: per advisor, the mandates it won (tier 1) or the votes whose winner
    was its own favourite (tier 3), as a mean per run and as a share of the navigator's
    decisions of that tier, for each navigator."""
    rows = {}
    for kind, tier, label in (("mandates_won", "1", "mandates won"), ("votes_won", "3", "votes won")):
        for r in runs:
            for name in r.get(kind, {}):
                rows.setdefault((tier, name), {"advisor": name, "tier": int(tier), "what": label})
    out = []
    for (tier, name), row in sorted(rows.items()):
        kind = "mandates_won" if tier == "1" else "votes_won"
        for nav in NAMES:
            mine = [r for r in runs if r["navigator"] == nav and kind in r]
            won = [r[kind].get(name, 0) for r in mine]
            decided = sum(r["decisions_by_tier"].get(tier, 0) for r in mine)
            row[nav] = (float(np.mean(won)) if won else math.nan, 100.0 * sum(won) / decided if decided else math.nan)
        out.append(row)
    for tier, label in (("0", "no advice, or no action survived: pause or escape"),):
        row = {"advisor": "(fallback)", "tier": 0, "what": label}
        for nav in NAMES:
            mine = [r for r in runs if r["navigator"] == nav]
            total = sum(sum(r["decisions_by_tier"].values()) for r in mine)
            n = [r["decisions_by_tier"].get(tier, 0) for r in mine]
            row[nav] = (float(np.mean(n)) if n else math.nan, 100.0 * sum(n) / total if total else math.nan)
        out.append(row)
    return out


def advisor_markdown(runs: list[dict]) -> list[str]:
    rows = advisor_rows(runs)
    if not any(r["tier"] for r in rows):
        return []
    lines = [f"## Which advisor decided (profile {profiles(runs)})", "",
             "Tier 1: the mandates each rule won (they decided). Tier 3: the votes whose winner was that voter's "
             "own favourite among the surviving actions (several voters can share one vote). Mean per run, and "
             "the share of the navigator's decisions of that tier.", "",
             "| advisor | tier | SemaFORR-A per run | SemaFORR-A share | SemaFORR per run | SemaFORR share |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        cells = []
        for nav in ("semaforr-a", "semaforr"):
            mean, share = r[nav]
            cells += ["-" if math.isnan(mean) else f"{mean:,.1f}", "-" if math.isnan(share) else f"{share:.1f}%"]
        lines.append(f"| {r['advisor']} | {r['tier']} | " + " | ".join(cells) + " |")
    return lines + [""]


def markdown(world: str, runs: list[dict], tables: dict[str, list[dict]]) -> str:
    n = {nav: sum(r["navigator"] == nav for r in runs) for nav in NAMES}
    lines = [f"# {world}: SemaFORR and SemaFORR-A (profile {profiles(runs)})", "",
             f"Runs: {n['semaforr']} SemaFORR, {n['semaforr-a']} SemaFORR-A. Mean ± standard deviation over runs. "
             f"Bold: the better navigator where the Wilcoxon signed-rank test on runs paired by task and "
             f"repetition gives p < {ALPHA} (paired, because both navigators meet the same targets with the "
             f"same seed; signed-rank, because 25 runs with stranded outliers are not normal). The paper's "
             f"columns are its GCWorld figures ({SOURCE}).", ""]
    for title, rows in tables.items():
        lines += [f"## {title} (profile {profiles(runs)})", "", "| figure | SemaFORR-A | SemaFORR | p | paper SemaFORR-A | paper SemaFORR |",
                  "|---|---|---|---|---|---|"]
        for row in rows:
            (ma, sa, _), (mb, sb, _) = row["semaforr-a"], row["semaforr"]
            p = row["p"]
            sig = not math.isnan(p) and p < ALPHA
            lower_better = row["key"] in ("travel_time_s", "distance_m", "total_time_s", "total_distance_m",
                                          "collisions", "planning_ms", "decision_ms", "wall_time_s",
                                          "travel_time_reached_s", "distance_reached_m", "unreached_time_pct",
                                          "false_give_ups", "retraces")
            b_better = (mb < ma) if lower_better else (mb > ma)
            pa, pb = row["paper semaforr-a"], row["paper semaforr"]
            lines.append(f"| {row['figure']} | {_cell(ma, sa, sig and not b_better)} | {_cell(mb, sb, sig and b_better)} "
                         f"| {'-' if math.isnan(p) else f'{p:.3g}'} | {'-' if math.isnan(pa) else f'{pa:,.2f}'} "
                         f"| {'-' if math.isnan(pb) else f'{pb:,.2f}'} |")
        lines.append("")
    return "\n".join(lines + advisor_markdown(runs) + entries_markdown(runs))


def time_by_entries(runs: list[dict], group: int = 5) -> list[tuple[int, int, float, float]]:
    """(first entry, last entry, SemaFORR-A's, SemaFORR's mean travel time over those entries of
    the task, per run): where the time exploring saves is saved."""
    mean = {}
    for nav in NAMES:
        mine = [r for r in runs if r["navigator"] == nav]
        n = max((len(r["per_target"]) for r in mine), default=0)
        mean[nav] = [sum(sum(t["time_s"] for t in r["per_target"][k:k + group]) for r in mine) / max(1, len(mine))
                     for k in range(0, n, group)]
    n = min(len(v) for v in mean.values()) if mean else 0
    last = max((len(r["per_target"]) for r in runs), default=0)
    return [(k * group, min(last, (k + 1) * group) - 1, mean["semaforr-a"][k], mean["semaforr"][k]) for k in range(n)]


def reached_by_entries(runs: list[dict], group: int = 5) -> list[tuple[int, int, float, float]]:
    """(first entry, last entry, SemaFORR-A's, SemaFORR's share of those entries reached, over all
    runs): whether SemaFORR-A catches up as it learns the floor in travel."""
    share = {}
    for nav in NAMES:
        mine = [r for r in runs if r["navigator"] == nav]
        n = max((len(r["per_target"]) for r in mine), default=0)
        share[nav] = []
        for k in range(0, n, group):
            done = [t["reached"] for r in mine for t in r["per_target"][k:k + group]]
            share[nav].append(sum(done) / max(1, len(done)))
    n = min(len(v) for v in share.values()) if share else 0
    last = max((len(r["per_target"]) for r in runs), default=0)
    return [(k * group, min(last, (k + 1) * group) - 1, share["semaforr-a"][k], share["semaforr"][k])
            for k in range(n)]


def entries_markdown(runs: list[dict]) -> list[str]:
    rows = time_by_entries(runs)
    if not rows:
        return []
    reached = reached_by_entries(runs)
    lines = [f"## Travel time and targets reached by entries of the task (profile {profiles(runs)})", "",
             "Mean per run of the travel time spent on each five entries of the task, in order, and the share "
             "of those entries reached over all runs: SemaFORR knows the floor's hallways from exploring before "
             "its first target, SemaFORR-A learns them in travel (`time_by_target.png`: the travel so far, "
             "exploration included, entry by entry; `success_by_target.png`: entry by entry).", "",
             "| entries | SemaFORR-A (s) | SemaFORR (s) | SemaFORR-A - SemaFORR (s) | SemaFORR-A reached | "
             "SemaFORR reached |", "|---|---|---|---|---|---|"]
    for (first, last, a, s), (_, _, ra, rs) in zip(rows, reached):
        lines.append(f"| {first}-{last} | {a:,.0f} | {s:,.0f} | {a - s:+,.0f} | {100 * ra:.1f}% | {100 * rs:.1f}% |")
    exp = [r["exploration_time_s"] for r in runs if r["navigator"] == "semaforr"]
    if exp:
        lines += ["", f"SemaFORR explored for {sum(exp) / len(exp):,.0f} s a run before its first target."]
    return lines


WORST_SHOWN = 3  # runs a navigator, in the table of the runs that reached fewest


def worst_runs(runs: list[dict], navigator: str, n: int = WORST_SHOWN) -> list[dict]:
    """The navigator's `n` runs that reached the smallest share of their reachable targets (all
    targets for unscored runs), the longest travel first among equals: the runs to look at."""
    mine = [r for r in runs if r["navigator"] == navigator]

    def share(r: dict) -> float:
        return r.get("reached_of_reachable", r["targets_reached"]) / max(1, r.get("targets_reachable",
                                                                                  r["targets_total"]))
    return sorted(mine, key=lambda r: (share(r), -r.get("travel_time_s", 0.0), r["task"], r["repeat"]))[:n]


def run_name(run: dict) -> str:
    """The run's file name in `runs/`, without its suffix: its `RunSpec`'s name."""
    from .runner import RunSpec

    return RunSpec(run["navigator"], run["task"], run["repeat"], run.get("seed", 0)).name


def worst_markdown(runs: list[dict], out_dir: Path) -> list[str]:
    lines = [f"## The runs that reached fewest (profile {profiles(runs)})", "",
             f"Each navigator's {WORST_SHOWN} runs with the smallest share of their reachable targets reached "
             "(the longest travel first among equals), with the run's picture where the experiment drew them "
             "(`semaforr experiment ... --png`: walls, skeleton, exploration in grey, travel in blue, each target "
             "green where reached and red where failed).", "",
             "| navigator | run | task | repetition (seed) | reached | travel (s) | picture |", "|---|---|---|---|---|---|---|"]
    for nav, label in NAMES.items():
        for r in worst_runs(runs, nav):
            name = run_name(r)
            drawn = (Path(out_dir) / "runs" / f"{name}.png").exists()
            reached = f"{r.get('reached_of_reachable', r['targets_reached'])} of " \
                      f"{r.get('targets_reachable', r['targets_total'])}"
            picture = f"[{name}.png](runs/{name}.png)" if drawn else "-"
            lines.append(f"| {label} | `{name}` | {Path(r['task']).stem} | {r['repeat']} ({r.get('seed', '-')}) | "
                         f"{reached} | {r.get('travel_time_s', 0.0):,.0f} | {picture} |")
    return lines + [""]


def write_report(out_dir: Path) -> dict:
    out_dir = Path(out_dir)
    runs = load_runs(out_dir)
    if not runs:
        raise FileNotFoundError(f"{out_dir / 'runs'}: no run files")
    meta = json.loads((out_dir / "experiment.json").read_text()) if (out_dir / "experiment.json").exists() else {}
    world = meta.get("world", runs[0].get("world", "?"))
    tables = {"Table 2: success and coverage": table(runs, ROWS2),
              "Table 3: travel time and distance": table(runs, ROWS3),
              "More: decisions, planning, model, collisions": table(runs, ROWS_MORE)}
    (out_dir / "tables.md").write_text(markdown(world, runs, tables).rstrip("\n") + "\n\n"
                                       + "\n".join(worst_markdown(runs, out_dir)))
    for name, rows in zip(("table2.csv", "table3.csv", "more.csv"), tables.values()):
        with open(out_dir / name, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["figure", "semaforr_a_mean", "semaforr_a_sd", "semaforr_mean", "semaforr_sd", "runs", "p",
                        "paper_semaforr_a", "paper_semaforr"])
            for row in rows:
                (ma, sa, na), (mb, sb, nb) = row["semaforr-a"], row["semaforr"]
                w.writerow([row["figure"], f"{ma:.4f}", f"{sa:.4f}", f"{mb:.4f}", f"{sb:.4f}", min(na, nb),
                            f"{row['p']:.6g}", row["paper semaforr-a"], row["paper semaforr"]])
    with open(out_dir / "advisors.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["profile", "advisor", "tier", "what", "semaforr_a_per_run", "semaforr_a_share_pct",
                    "semaforr_per_run", "semaforr_share_pct"])
        for r in advisor_rows(runs):
            w.writerow([profiles(runs), r["advisor"], r["tier"], r["what"], *(f"{v:.4f}" for v in r["semaforr-a"]),
                        *(f"{v:.4f}" for v in r["semaforr"])])
    return {"world": world, "profile": profiles(runs), "runs": len(runs), "tables": [str(out_dir / "tables.md")],
            "figures": [str(p) for p in write_figures(out_dir, world, runs)]}


def _floor(world: str, runs: list[dict]):
    """(bounds, wall segments) of the experiment's world for the map figures; without the
    world file (a copied folder of run files), bounds from the models and no walls."""
    try:
        from worlds import load_world

        w = load_world(world)
        return w.bounds, w.segments
    except Exception:
        pts = [(x, y) for r in runs for m in (r.get("model_initial"), r.get("model_final")) if m
               for x, y, _ in m["regions"]]
        if not pts:
            return None, None
        xs, ys = zip(*pts)
        return (min(xs) - 2, min(ys) - 2, max(xs) + 2, max(ys) + 2), None


def write_figures(out_dir: Path, world: str, runs: list[dict]) -> list[Path]:
    from .figures import (coverage_heat_map, line_chart, plan_map, skeleton_map, success_by_target, time_by_target,
                          xy_chart)

    made = []
    png = out_dir / "success_by_target.png"
    line_chart(success_by_target(runs), png, f"{world}: share of runs reaching each entry of the task",
               "entry of the task (0 = first)", "reached")
    made.append(png)
    png = out_dir / "time_by_target.png"
    xy_chart(time_by_target(runs), png, f"{world}: travel time so far, exploration included (mean of runs)",
             "entries of the task done (0: SemaFORR's exploration only)", "travel (s)")
    made.append(png)
    over = {nav: [[(t / 60.0, 100.0 * c) for t, c in r["coverage_over_time"]] for r in runs
                  if r["navigator"] == nav and r.get("coverage_over_time")] for nav in NAMES}
    if any(over.values()):
        png = out_dir / "coverage_over_time.png"
        xy_chart(over, png, f"{world}: coverage of the free 1 m cells by the skeleton, each run",
                 "simulated minutes (exploration, then the task)", "coverage (%)")
        made.append(png)
    bounds, segments = _floor(world, runs)
    if bounds is None:
        return made
    png = out_dir / "coverage_heat_map.png"
    if coverage_heat_map(runs, png, f"{world}: coverage after exploration", bounds, segments):
        made.append(png)
    first = sorted((r for r in runs if r["navigator"] == "semaforr" and r.get("model_initial")),
                   key=lambda r: (r["repeat"], r["task"]))
    if first:
        png = out_dir / "skeleton.png"
        skeleton_map(first[0], png, f"{world}: the skeleton after exploration ({Path(first[0]['task']).stem}, "
                                    f"repetition {first[0]['repeat']})", bounds, segments)
        made.append(png)
        png = out_dir / "plan.png"
        if plan_map(first[0], png, f"{world}: a plan", bounds, segments):
            made.append(png)
    return made
