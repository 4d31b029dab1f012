"""`semaforr experiment`: SemaFORR and SemaFORR-A on every task and repetition.

Up to `jobs` runs go at once, each in a worker process (`services.experiment.worker`, the cores
wired in one process, a world loaded and each seed explored once per worker); with
`transport="zenoh"` or `rrd`, each run is instead its own `semaforr run` process (five services
over Zenoh, or a recording). A run's JSON is written to a temporary name and renamed when
complete, so an interrupted experiment resumes without redoing finished runs (and never
mistakes a half-written file for one). Repetition r of a task runs with seed `seed + r` (the
start heading of the exploration and every tie). As each run finishes, this process marks its
targets reachable or not and scores it (`services.experiment.spl`) against the true map.
"""

from __future__ import annotations

import json
import select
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


def _finish(spec: RunSpec, tmp: Path, runs_dir: Path, score) -> dict:
    result = json.loads(tmp.read_text())
    result["navigator"], result["task"], result["repeat"] = spec.navigator, spec.task, spec.repeat
    if score is not None:
        score(result)
    final = runs_dir / f"{spec.name}.json"
    tmp.write_text(json.dumps(result, indent=1))
    tmp.rename(final)
    return result


class _Worker:
    """One `services.experiment.worker` process: a JSON line in per run, a JSON line out."""

    def __init__(self, world: str, explore_minutes, extra: list[str], env, log: Path):
        argv = [sys.executable, "-m", "services.experiment.worker", world, *extra]
        if explore_minutes is not None:
            argv += ["--explore-minutes", str(explore_minutes)]
        self.log = open(log, "a")
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log,
                                     env=env, text=True, bufsize=1)
        self.job: tuple[RunSpec, Path] | None = None
        self.peak_mb = 0.0  # the worker's peak resident memory, as it last reported

    def give(self, spec: RunSpec, tmp: Path) -> None:
        self.job = (spec, tmp)
        self.proc.stdin.write(json.dumps({"name": spec.name, "targets": spec.task, "seed": spec.seed,
                                          "ablation": spec.navigator == "semaforr-a", "out": str(tmp)}) + "\n")
        self.proc.stdin.flush()

    def close(self) -> None:
        if self.proc.stdin:
            self.proc.stdin.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.log.close()


def run_experiment(world: str, tasks: list[str], out_dir: Path, repeats: int = 5, jobs: int = 2, seed: int = 0,
                   explore_minutes: float | None = None, extra: list[str] | None = None, env=None,
                   progress=None, transport: str = "local", rrd: bool = False, score=None) -> dict:
    """Run what is missing in `out_dir/runs/`; return {"runs", "done", "skipped", "failed": [names]}.

    `progress(done, total, reached)` after each finished run; `score(result)` adds to a run's
    JSON before it is kept (reachability and SPL)."""
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    specs = plan_runs(tasks, repeats, seed)
    (out_dir / "experiment.json").write_text(json.dumps(
        {"world": world, "tasks": tasks, "repeats": repeats, "seed": seed, "explore_minutes": explore_minutes,
         "transport": transport, "runs": [s.name for s in specs]}, indent=1))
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

    def finished(spec: RunSpec, ok: bool, tmp: Path) -> None:
        nonlocal done, reached
        done += 1
        if ok and tmp.exists():
            reached += _finish(spec, tmp, runs_dir, score)["targets_reached"]
        else:
            failed.append(spec.name)
        if progress is not None:
            progress(done, len(specs), reached)

    if transport == "local" and not rrd:
        workers = [_Worker(world, explore_minutes, extra or [], env, out_dir / f"worker-{k}.log")
                   for k in range(min(max(1, jobs), max(1, len(todo))))] if todo else []
        try:
            for w in workers:
                if todo:
                    spec = todo.pop(0)
                    w.give(spec, runs_dir / f"{spec.name}.json.part")
            while any(w.job for w in workers):
                ready = select.select([w.proc.stdout for w in workers if w.job], [], [], 1.0)[0]
                for w in workers:
                    if w.job is None or w.proc.stdout not in ready:
                        continue
                    line = w.proc.stdout.readline()
                    spec, tmp = w.job
                    w.job = None
                    if not line:  # the worker died: its run failed, and so does the rest of its share
                        finished(spec, False, tmp)
                        continue
                    reply = json.loads(line)
                    w.peak_mb = max(w.peak_mb, float(reply.get("peak_rss_mb", 0.0)))
                    finished(spec, bool(reply.get("ok")), tmp)
                    if todo:
                        nxt = todo.pop(0)
                        w.give(nxt, runs_dir / f"{nxt.name}.json.part")
            for spec in todo:  # left over because every worker died
                finished(spec, False, runs_dir / f"{spec.name}.json.part")
            peaks = [w.peak_mb for w in workers]
        finally:
            for w in workers:
                w.close()
    else:
        running: list[tuple[RunSpec, subprocess.Popen, Path]] = []
        while todo or running:
            while todo and len(running) < max(1, jobs):
                spec = todo.pop(0)
                tmp = runs_dir / f"{spec.name}.json.part"
                more = [*(extra or []), "--transport", transport]
                if rrd:
                    more += ["--rrd", str(runs_dir / f"{spec.name}.rrd")]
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
                finished(spec, proc.returncode == 0, tmp)
    return {"runs": len(specs), "done": len(specs) - skipped - len(failed), "skipped": skipped, "failed": failed,
            "wall_time_s": round(time.perf_counter() - t0, 1), "worker_peak_rss_mb": peaks}
