"""An experiment's in-process runs on a Dask distributed cluster.

`--cluster ADDRESS` sends the runs to a running scheduler (`dask scheduler` on one machine,
`dask worker ADDRESS` on each of the others; README, "Experiments on a cluster"). Without it a
local cluster of `--jobs` worker processes (one thread each) stands in, so both go through this
one code path.

What crosses a process boundary is msgpack bytes: each task's argument is an encoded
`RunOrder` and its result an encoded `RunOutcome` (the run's JSON inside), validated when this
process decodes it. Dask itself still pickles its task graph, which here holds the reference to
`services.experiment.worker.run_order` (module and name, no code), the bytes and the task's key;
it cannot be told not to (its `distributed.scheduler.pickle = false` makes a scheduler refuse to
start since 2023.4).

Nothing is lost or counted twice. The scheduler gives a run whose worker died to another worker
(up to `distributed.scheduler.allowed-failures` deaths, 3 by default, before it counts the run
failed); a run's key is unique to this submission, so its result arrives here once; and only
this process writes a run's JSON, under a temporary name renamed when complete.
"""

from __future__ import annotations

import importlib.util
import uuid
from pathlib import Path

from shared.messages import MessageError, RunOrder, RunOutcome, decode, encode


# Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536 (`distributed.nanny.pre-spawn-environ`),
# which hands freed memory back to the system at once. Set explicitly, it also fixes glibc's mmap
# threshold at 128 kB, so every array larger than that (a route's cost field, a scan's samples) is
# mapped afresh and faulted in page by page: a GCWorld experiment spent a quarter of its CPU in the
# kernel (761 s of 3,012) and its runs took about twice their in-process wall time. Unset, a
# worker allocates as `semaforr run` does (docs/RESULTS.md, "Experiment workers' memory").
WORKER_MALLOC = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


def local_cluster(workers: int, env: dict | None = None):
    """A local Dask cluster of `workers` processes, one thread each, no memory limit (a nanny would
    otherwise restart a worker at 95% of total / workers), allocating as a plain process does
    (`WORKER_MALLOC`); `env`'s PYTHONPATH, when it has one, is the workers' too."""
    import dask
    from distributed import LocalCluster

    worker_env = {"PYTHONPATH": env["PYTHONPATH"]} if env and env.get("PYTHONPATH") else {}
    with dask.config.set(WORKER_MALLOC):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, memory_limit=0,
                            dashboard_address=":0", env=worker_env)


def dashboard_line(link: str | None, local: bool) -> str:
    """What to print about the dashboard: its address, and whether it can draw anything."""
    if not link:
        return "dashboard: none (the scheduler serves no HTTP)"
    if local and importlib.util.find_spec("bokeh") is None:
        return f"dashboard: {link} (bokeh is not installed here, so it only says so; pip install bokeh)"
    return f"dashboard: {link}" + ("" if local else " (it needs bokeh where the scheduler runs)")


def orders(world: str, todo, explore_minutes: float | None, extra: list[str], png: bool = False) -> list[bytes]:
    return [encode(RunOrder(spec.name, world, spec.task, spec.seed, spec.navigator == "semaforr-a", list(extra),
                            explore_minutes, png)) for spec in todo]


def run_on_cluster(world: str, todo: list, runs_dir: Path, address: str | None, jobs: int,
                   explore_minutes: float | None, extra: list[str], env: dict | None, finished, say,
                   png: bool = False) -> list[float]:
    """Run `todo` (RunSpecs) on the cluster; `finished(spec, result or None, png bytes)` for each,
    in the order they end (`png`: each run drawn too). Returns the peak resident memory (MB) each
    worker reported."""
    if not todo:
        return []
    from distributed import Client, as_completed

    from .worker import run_order

    local = None
    if address is None:
        local = local_cluster(max(1, min(jobs, len(todo))), env)
        address = local.scheduler_address
    peaks: dict[str, float] = {}
    try:
        with Client(address) as client:
            say(f"cluster: {address} ({'local, ' if local else ''}"
                f"{len(client.scheduler_info(n_workers=-1)['workers'])} workers)")
            say(dashboard_line(client.dashboard_link, local is not None))
            token = uuid.uuid4().hex[:8]
            by_key = {}
            futures = []
            for k, (spec, payload) in enumerate(zip(todo, orders(world, todo, explore_minutes, extra, png))):
                # earlier runs first (a task's runs share the scorer's fields for its targets)
                fut = client.submit(run_order, payload, key=f"run-{token}-{spec.name}", pure=False,
                                    priority=len(todo) - k)
                by_key[fut.key] = spec
                futures.append(fut)
            for fut in as_completed(futures):
                spec = by_key[fut.key]
                try:
                    outcome = decode(fut.result(), RunOutcome)
                    if outcome.name != spec.name:
                        raise MessageError(RunOutcome.KIND, "name", f"expected {spec.name!r}, got {outcome.name!r}")
                except Exception as exc:  # KilledWorker after too many deaths, or a bad answer
                    (runs_dir / f"{spec.name}.log").write_text(f"{type(exc).__name__}: {exc}\n")
                    finished(spec, None, b"")
                    continue
                peaks[outcome.worker] = max(peaks.get(outcome.worker, 0.0), outcome.peak_rss_mb)
                if not outcome.ok:
                    (runs_dir / f"{spec.name}.log").write_text(f"on {outcome.worker}\n{outcome.error}")
                finished(spec, outcome.result() if outcome.ok else None, outcome.png)
                fut.release()
    finally:
        if local is not None:
            local.close()
    return sorted(peaks.values())
