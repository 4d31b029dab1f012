"""`semaforr experiment`: SemaFORR and SemaFORR-A on every task and repetition.

Each run is a `semaforr run ... --json` process; up to `jobs` run at once. A run's JSON is
written to a temporary name and renamed when complete, so an interrupted experiment resumes
without redoing finished runs (and never mistakes a half-written file for one). Repetition r of
a task runs with seed `seed + r` (the start heading of the exploration and every tie).
"""

from __future__ import annotations

import json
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
    return [RunSpec(nav, task, r, seed + r) for r in range(repeats) for task in tasks for nav in NAVIGATORS]


def run_argv(world: str, spec: RunSpec, out: Path, explore_minutes: float | None, extra: list[str]) -> list[str]:
    argv = [sys.executable, "-m", "services.cli", "run", world, "--targets", spec.task, "--seed", str(spec.seed),
            "--json", str(out), *extra]
    if spec.navigator == "semaforr-a":
        argv.append("--ablation")
    if explore_minutes is not None:
        argv += ["--explore-minutes", str(explore_minutes)]
    return argv


def run_experiment(world: str, tasks: list[str], out_dir: Path, repeats: int = 5, jobs: int = 2, seed: int = 0,
                   explore_minutes: float | None = None, extra: list[str] | None = None, env=None,
                   progress=None) -> dict:
    """Run what is missing in `out_dir/runs/`; return {"done", "skipped", "failed": [names]}.

    `progress(done, total, reached)` after each finished run."""
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    specs = plan_runs(tasks, repeats, seed)
    (out_dir / "experiment.json").write_text(json.dumps(
        {"world": world, "tasks": tasks, "repeats": repeats, "seed": seed, "explore_minutes": explore_minutes,
         "runs": [s.name for s in specs]}, indent=1))
    todo = [s for s in specs if not (runs_dir / f"{s.name}.json").exists()]
    skipped = len(specs) - len(todo)
    reached = sum(json.loads((runs_dir / f"{s.name}.json").read_text())["targets_reached"]
                  for s in specs if (runs_dir / f"{s.name}.json").exists())
    running: list[tuple[RunSpec, subprocess.Popen, Path]] = []
    failed: list[str] = []
    done = skipped
    if progress is not None:
        progress(done, len(specs), reached)
    while todo or running:
        while todo and len(running) < max(1, jobs):
            spec = todo.pop(0)
            tmp = runs_dir / f"{spec.name}.json.part"
            log = open(runs_dir / f"{spec.name}.log", "w")
            proc = subprocess.Popen(run_argv(world, spec, tmp, explore_minutes, extra or []), stdout=log,
                                    stderr=subprocess.STDOUT, env=env)
            log.close()
            running.append((spec, proc, tmp))
        time.sleep(0.2)
        for item in list(running):
            spec, proc, tmp = item
            if proc.poll() is None:
                continue
            running.remove(item)
            done += 1
            if proc.returncode == 0 and tmp.exists():
                result = json.loads(tmp.read_text())
                result["navigator"], result["task"], result["repeat"] = spec.navigator, spec.task, spec.repeat
                final = runs_dir / f"{spec.name}.json"
                tmp.write_text(json.dumps(result, indent=1))
                tmp.rename(final)
                reached += result["targets_reached"]
            else:
                failed.append(spec.name)
            if progress is not None:
                progress(done, len(specs), reached)
    return {"runs": len(specs), "done": len(specs) - skipped - len(failed), "skipped": skipped, "failed": failed}
