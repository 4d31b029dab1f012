"""`semaforr bench score DIR`: scoring's memory and time, and whether it still gives the figures
an experiment's run files hold.

It scores every run of an experiment again against the true map (the 2 cm body space, the shortest
ways, SPL) and compares each run's scored fields with those in its file: a change to how scoring
computes must leave every verdict and figure as it was. Peak memory is this process's maximum
resident set (what the experiment's main process pays for scoring).
"""

from __future__ import annotations

import copy
import json
import resource
import time
from pathlib import Path

SCORED = ("targets_reachable", "reached_of_reachable", "success_rate_reachable", "false_give_ups", "spl",
          "reach_resolution_m")
PER_TARGET = ("reachable", "shortest_m", "spl")


def peak_rss_mb() -> float:
    return round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)  # Linux: KB


def rescore(out_dir: Path, make_geodesics) -> dict:
    """Score the runs in `out_dir/runs/` again with `make_geodesics()`; count those whose scored
    fields differ from their file's."""
    from .spl import score_run

    runs = sorted((out_dir / "runs").glob("*.json"))
    if not runs:
        raise FileNotFoundError(f"no run files in {out_dir / 'runs'}")
    before = peak_rss_mb()
    t0 = time.perf_counter()
    geo = make_geodesics()
    t1 = time.perf_counter()
    differ = []
    for path in runs:
        kept = json.loads(path.read_text())
        again = copy.deepcopy(kept)
        for t in again["per_target"]:
            for key in PER_TARGET:
                t.pop(key, None)
        score_run(again, geo)
        same = all(kept.get(k) == again.get(k) for k in SCORED) and all(
            a.get(k) == b.get(k) for a, b in zip(kept["per_target"], again["per_target"]) for k in PER_TARGET)
        if not same:
            differ.append(path.stem)
    return {"runs": len(runs), "differ": differ, "geodesics_s": round(t1 - t0, 1),
            "scoring_s": round(time.perf_counter() - t1, 1), "peak_rss_before_mb": before,
            "peak_rss_mb": peak_rss_mb()}
