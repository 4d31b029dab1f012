"""`semaforr experiment`: SemaFORR and SemaFORR-A on every task and repetition.

Runs go to a Dask cluster (`services.experiment.cluster`): the one at `--cluster ADDRESS`, or a
local one of `--jobs` worker processes, each running one run at a time
(`services.experiment.worker`: the cores wired in one process, a world loaded and each seed
explored once per worker). A worker that dies mid-run has that run retried on another. With
`transport="zenoh"` or `rrd`, each run is instead its own `semaforr run` process (five services
over Zenoh, or a recording), `--jobs` at a time on this machine. This process writes each run's
JSON to a temporary name and renames it when complete, so an interrupted experiment resumes
without redoing finished runs (and never mistakes a half-written file for one). Repetition r of
a task runs with seed `seed + r` (the start heading of the exploration and every tie). As each
run finishes, this process marks its targets reachable or not and scores it
(`services.experiment.spl`) against the true map.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

NAVIGATORS = ("semaforr", "semaforr-a")


@dataclass(frozen=True)
class RunSpec:
    navigator: str
    task: str  # the target file's path (or a world's list name)
    repeat: int
    seed: int

    @property
    def name(self) -> str:
        return f"{self.navigator}--{Path(self.task).stem}--r{self.repeat}"


def plan_runs(tasks: list[str], repeats: int, seed: int) -> list[RunSpec]:
    """Task by task, each task's repetitions, both navigators. A task's runs come together so the
    scorer's shortest-way fields for its targets (`spl.Geodesics`, the newest KEEP kept) are
    computed once, not once per repetition; a worker keeps each seed's exploration, so the order
    costs no exploring."""
    return [RunSpec(nav, task, r, seed + r) for task in tasks for r in range(repeats) for nav in NAVIGATORS]


def run_argv(world: str, spec: RunSpec, out: Path, explore_minutes: float | None, extra: list[str]) -> list[str]:
    argv = [sys.executable, "-m", "services.cli", "run", world, "--targets", spec.task, "--seed", str(spec.seed),
            "--json", str(out), *extra]
    if spec.navigator == "semaforr-a":
        argv.append("--ablation")
    if explore_minutes is not None:
        argv += ["--explore-minutes", str(explore_minutes)]
    return argv


def _keep(spec: RunSpec, result: dict, runs_dir: Path, score, png: bytes = b"") -> dict:
    """Score a finished run and write its JSON under its final name in one rename, so the file
    appears once, complete, or not at all; its picture (`png`, bytes) first, the same way, so a
    run's JSON is never there without the picture that was asked for."""
    result["navigator"], result["task"], result["repeat"] = spec.navigator, spec.task, spec.repeat
    if score is not None:
        score(result)
    if png:
        part = runs_dir / f"{spec.name}.png.part"
        part.write_bytes(png)
        os.replace(part, runs_dir / f"{spec.name}.png")
    tmp = runs_dir / f"{spec.name}.json.part"
    tmp.write_text(json.dumps(result, indent=1))
    os.replace(tmp, runs_dir / f"{spec.name}.json")
    return result


def run_experiment(world: str, tasks: list[str], out_dir: Path, repeats: int = 5, jobs: int = 2, seed: int = 0,
                   explore_minutes: float | None = None, extra: list[str] | None = None, env=None,
                   progress=None, transport: str = "local", rrd: bool = False, score=None,
                   cluster: str | None = None, say=None, png: bool = False) -> dict:
    """Run what is missing in `out_dir/runs/`; return {"runs", "done", "skipped", "failed": [names]}.

    `progress(done, total, reached)` after each finished run; `score(result)` adds to a run's
    JSON before it is kept (reachability and SPL); `say(line)` hears about the cluster (its
    dashboard). In-process runs go to the Dask cluster at `cluster`, or to a local one of `jobs`
    worker processes (`services.experiment.cluster`). `png`: each run is also drawn,
    `runs/NAME.png` (`services.arbiter.figure`)."""
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    specs = plan_runs(tasks, repeats, seed)
    (out_dir / "experiment.json").write_text(json.dumps(
        {"world": world, "tasks": tasks, "repeats": repeats, "seed": seed, "explore_minutes": explore_minutes,
         "transport": transport, "png": png, "runs": [s.name for s in specs]}, indent=1))
    todo = [s for s in specs if not (runs_dir / f"{s.name}.json").exists()]
    skipped = len(specs) - len(todo)
    reached = sum(json.loads((runs_dir / f"{s.name}.json").read_text())["targets_reached"]
                  for s in specs if (runs_dir / f"{s.name}.json").exists())
    failed: list[str] = []
    peaks: list[float] = []
    done = skipped
    t0 = time.perf_counter()
    if progress is not None:
        progress(done, len(specs), reached)

    def finished(spec: RunSpec, result: dict | None, picture: bytes = b"") -> None:
        nonlocal done, reached
        done += 1
        if result is not None:
            reached += _keep(spec, result, runs_dir, score, picture)["targets_reached"]
        else:
            failed.append(spec.name)
        if progress is not None:
            progress(done, len(specs), reached)

    if transport == "local" and not rrd:
        from .cluster import run_on_cluster

        peaks = run_on_cluster(world, todo, runs_dir, cluster, jobs, explore_minutes, extra or [], env, finished,
                               say or (lambda line: None), png)
    else:
        running: list[tuple[RunSpec, subprocess.Popen, Path]] = []
        while todo or running:
            while todo and len(running) < max(1, jobs):
                spec = todo.pop(0)
                tmp = runs_dir / f"{spec.name}.json.part"
                more = [*(extra or []), "--transport", transport]
                if transport == "zenoh" and jobs > 1:  # runs side by side: one chain per CPU is not theirs
                    more += ["--placement", "off"]
                if rrd:
                    more += ["--rrd", str(runs_dir / f"{spec.name}.rrd")]
                if png:
                    more += ["--png", str(runs_dir / f"{spec.name}.png.part")]
                with open(runs_dir / f"{spec.name}.log", "w") as log:
                    proc = subprocess.Popen(run_argv(world, spec, tmp, explore_minutes, more), stdout=log,
                                            stderr=subprocess.STDOUT, env=env)
                running.append((spec, proc, tmp))
            time.sleep(0.2)
            for item in list(running):
                spec, proc, tmp = item
                if proc.poll() is None:
                    continue
                running.remove(item)
                ok = proc.returncode == 0 and tmp.exists()
                drawn = runs_dir / f"{spec.name}.png.part"
                picture = drawn.read_bytes() if ok and png and drawn.exists() else b""
                drawn.unlink(missing_ok=True)
                finished(spec, json.loads(tmp.read_text()) if ok else None, picture)
    return {"runs": len(specs), "done": len(specs) - skipped - len(failed), "skipped": skipped, "failed": failed,
            "wall_time_s": round(time.perf_counter() - t0, 1), "worker_peak_rss_mb": peaks,
            "main_peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)}  # Linux: KB
