"""The task an experiment worker runs: one run, msgpack bytes in, msgpack bytes out.

`run_order(payload)` is what the runner submits to the Dask cluster (a local one of `--jobs`
worker processes, or `--cluster ADDRESS`). Its argument is an encoded `shared.messages.RunOrder`
and its result an encoded `RunOutcome` (the run's JSON inside), both validated on decode, so no
project object is pickled: Dask pickles only the reference to this function (its module and
name), and the worker imports this module to call it.

A worker process loads the world once and keeps each seed's exploration
(`services.arbiter.run.explore`): exploration depends only on the world, the config and the
seed, and the five tasks of a repetition share a seed, so a repetition explores once per worker
instead of once per task. A run started from a kept exploration is the run it would have been
(a test shows it). The run's JSON (and, with `experiment --png`, its picture) goes back to the
client, which scores it and writes it; the worker writes no files.
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import os
import resource
import socket
import threading
import traceback

from shared.messages import RunOrder, RunOutcome, decode, encode

KEEP_SETUPS = 2  # (world, config) pairs a worker keeps loaded: one experiment at a time, and the next
_setups: dict[tuple, dict] = {}
_lock = threading.Lock()  # Dask may run tasks in threads; one run at a time per setup is what we keep


def _config_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="experiment worker", add_help=False)
    ap.add_argument("--config")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--profile")
    return ap


def _setup(order: RunOrder) -> dict:
    from shared.config import apply_overrides, load_config
    from worlds import load_world

    key = (order.world, tuple(order.config_args), order.explore_minutes)
    if key not in _setups:
        args = _config_parser().parse_args(order.config_args)
        cfg = load_config(args.config, args.set, args.profile)
        if order.explore_minutes is not None:
            apply_overrides(cfg, [f"explorer.minutes={order.explore_minutes}"])
        world = load_world(order.world, cfg.robot.radius_m, cfg.sim.start)
        _setups[key] = {"world": world, "cfg": cfg, "profile": args.profile or "default", "kept": {}}
        while len(_setups) > KEEP_SETUPS:
            del _setups[next(iter(_setups))]
    return _setups[key]


def run_one(order: RunOrder, png=None) -> dict:
    """The run's JSON (as `semaforr run --json` writes it) for one order, in this process; with
    `png` (a binary file), the run's picture is drawn into it."""
    from services.arbiter.run import explore, run_task
    from worlds import task_targets

    with _lock:
        setup = _setup(order)
        world, cfg = setup["world"], setup["cfg"]
        targets = task_targets(world, order.targets, cfg.navigation)
        explored = None
        if not order.ablation:
            if order.seed not in setup["kept"]:  # a few MB each (GCWorld's sensed map is 2.3 MB)
                setup["kept"][order.seed] = explore(world, cfg, order.seed, False)
            explored = setup["kept"][order.seed]
        result = run_task(world, cfg, targets, seed=order.seed, ablation=order.ablation, explored=explored,
                          png=png if png is not None else "")
    result["profile"] = setup["profile"]
    return result


def run_order(payload: bytes) -> bytes:
    """The Dask task: an encoded `RunOrder` in, an encoded `RunOutcome` out. A run that fails is
    answered as failed (with its traceback), never raised: an exception would be pickled."""
    order = decode(payload, RunOrder)
    where = f"{socket.gethostname()}:{os.getpid()}"
    try:
        picture = io.BytesIO() if order.png else None  # the worker writes no files: the picture travels back
        result_json = json.dumps(run_one(order, picture), indent=1)
        outcome = RunOutcome(order.name, True, result_json=result_json, worker=where,
                             png=picture.getvalue() if picture is not None else b"")
    except Exception as exc:
        outcome = RunOutcome(order.name, False, error=f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}",
                             worker=where)
    peak = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)  # Linux: KB
    return encode(dataclasses.replace(outcome, peak_rss_mb=peak))
