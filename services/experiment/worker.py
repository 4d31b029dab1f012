"""One experiment worker: a process that runs in-process runs one after another.

The runner starts `--jobs` of these (`python -m services.experiment.worker WORLD`) and sends
each a JSON line per run on stdin: {"name", "targets", "seed", "ablation", "out"}. The worker
writes the run's JSON to `out` and answers one JSON line on stdout: {"name", "ok", "error"}.
Nothing but JSON crosses the process boundary.

A worker loads the world once and keeps each seed's exploration (`services.arbiter.run.explore`):
exploration depends only on the world, the config and the seed, and the five tasks of a
repetition share a seed, so a repetition explores once per worker instead of once per task.
A run started from a kept exploration is the run it would have been (a test shows it).
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import traceback
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m services.experiment.worker")
    ap.add_argument("world")
    ap.add_argument("--config")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--profile")
    ap.add_argument("--explore-minutes", type=float)
    args = ap.parse_args(argv)

    from services.arbiter.run import explore, run_task
    from shared.config import apply_overrides, load_config
    from worlds import load_world, read_targets

    cfg = load_config(args.config, args.set, args.profile)
    if args.explore_minutes is not None:
        apply_overrides(cfg, [f"explorer.minutes={args.explore_minutes}"])
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    kept: dict[int, object] = {}
    for line in sys.stdin:
        if not line.strip():
            continue
        job = json.loads(line)
        try:
            targets = read_targets(world, job["targets"])
            ablation = bool(job["ablation"])
            seed = int(job["seed"])
            explored = None
            if not ablation:
                if seed not in kept:  # a few MB each (GCWorld's sensed map is 2.3 MB)
                    kept[seed] = explore(world, cfg, seed, False)
                explored = kept[seed]
            result = run_task(world, cfg, targets, seed=seed, ablation=ablation, explored=explored)
            result["profile"] = args.profile or "default"
            Path(job["out"]).write_text(json.dumps(result, indent=1))
            reply = {"name": job["name"], "ok": True}
        except Exception as exc:  # a run that fails is reported, and the worker takes the next one
            traceback.print_exc(file=sys.stderr)
            reply = {"name": job["name"], "ok": False, "error": f"{type(exc).__name__}: {exc}"}
        reply["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)  # Linux: KB
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
