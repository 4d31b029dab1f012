"""Experiments on a Dask cluster: a worker killed mid-experiment, the same runs as one process,
and the bytes that cross to a worker."""

import json
import os
import signal
import threading
import time

import msgpack
import pytest

from services.experiment.runner import plan_runs, run_experiment
from services.experiment.worker import run_order
from shared.messages import MessageError, RunOrder, RunOutcome, decode, encode

TIMINGS = ("wall_time_s", "planning_time_s", "plan_ms", "skeleton_update_ms", "decision_ms", "learn_ms")


def _timeless(run: dict) -> dict:
    """A run's JSON without what the clock measured (everything else follows from the seed)."""
    return {k: v for k, v in run.items() if k not in TIMINGS}


def _tiny(tmp_path, **kw):
    return run_experiment("corridor", ["task-1"], tmp_path / "xp", explore_minutes=1, score=None, **kw)


def test_an_order_with_a_negative_seed_or_an_outcome_without_a_trajectory_or_with_a_picture_not_png_is_refused():
    bad = msgpack.packb({"kind": "run_order", "v": RunOrder.VERSION, "name": "n", "world": "corridor", "targets": "task-1",
                         "seed": -1, "ablation": False})
    with pytest.raises(MessageError, match="seed"):
        run_order(bad)
    no_sha = encode(RunOutcome("n", True, json.dumps({"targets_reached": 1, "targets_total": 1, "per_target": []})))
    with pytest.raises(MessageError, match="trajectory_sha256"):
        decode(no_sha, RunOutcome)
    run = json.dumps({"targets_reached": 1, "targets_total": 1, "per_target": [], "trajectory_sha256": "ab"})
    with pytest.raises(MessageError, match="png"):
        decode(encode(RunOutcome("n", True, run, png=b"GIF89a")), RunOutcome)
    failed = decode(encode(RunOutcome("n", False, error="boom")), RunOutcome)
    assert not failed.ok and failed.error == "boom"  # a failed run needs no JSON


def test_a_run_that_fails_on_a_worker_comes_back_as_failed_not_raised():
    order = RunOrder("n", "corridor", "no-such-list", 0, True, [], 1.0)
    outcome = decode(run_order(encode(order)), RunOutcome)
    assert not outcome.ok and outcome.name == "n" and "no-such-list" in outcome.error and outcome.peak_rss_mb > 0


@pytest.mark.integration
def test_a_run_on_the_local_cluster_is_the_run_of_one_process_and_its_picture_the_one_it_draws(tmp_path):
    from services.arbiter.run import run_task
    from shared.config import apply_overrides, load_config
    from worlds import load_world, read_targets

    status = _tiny(tmp_path, repeats=1, jobs=2, png=True)
    assert status["done"] == 2 and status["failed"] == [] and len(status["worker_peak_rss_mb"]) >= 1
    cfg = load_config(None, [], None)
    apply_overrides(cfg, ["explorer.minutes=1.0"])
    world = load_world("corridor", cfg.robot.radius_m, cfg.sim.start)
    for spec in plan_runs(["task-1"], 1, 0):
        kept = json.loads((tmp_path / "xp" / "runs" / f"{spec.name}.json").read_text())
        drawn = tmp_path / f"{spec.name}-alone.png"
        alone = run_task(world, cfg, read_targets(world, "task-1"), seed=spec.seed,
                         ablation=spec.navigator == "semaforr-a", png=str(drawn))
        # the worker drew it into bytes that came back in its answer; the client wrote them
        assert (tmp_path / "xp" / "runs" / f"{spec.name}.png").read_bytes() == drawn.read_bytes()
        alone.update(profile="default", navigator=spec.navigator, task=spec.task, repeat=spec.repeat)
        assert kept["trajectory_sha256"] == alone["trajectory_sha256"]
        assert _timeless(kept) == json.loads(json.dumps(_timeless(alone)))  # the whole JSON, as written


@pytest.mark.integration
def test_a_local_clusters_workers_allocate_memory_as_a_plain_process_does(monkeypatch):
    # Dask's own default gives its workers MALLOC_TRIM_THRESHOLD_=65536, which made GCWorld runs
    # fault every large array in page by page (a quarter of the experiment's CPU in the kernel)
    from distributed import Client

    from services.experiment.cluster import local_cluster

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    with local_cluster(1) as cluster, Client(cluster) as client:
        seen = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    assert list(seen.values()) == [None]


@pytest.mark.integration
def test_a_worker_killed_mid_experiment_has_its_run_retried_and_every_run_is_kept_once(tmp_path):
    from distributed import Client

    from services.experiment.cluster import local_cluster

    ends: list[tuple[int, int]] = []  # (done, reached) as each run ends
    killed: dict = {}
    with local_cluster(2) as cluster, Client(cluster) as client:

        def kill_one_mid_run() -> None:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and not killed:
                busy = {w: keys for w, keys in client.processing().items() if keys}
                if busy and ends and ends[-1][0] < 2:  # runs still to come
                    time.sleep(0.5)  # into the run (a corridor run takes a few seconds)
                    worker, keys = next(iter(client.processing().items()))
                    if keys and ends[-1][0] < 3:
                        pid = client.run(os.getpid, workers=[worker])[worker]
                        os.kill(pid, signal.SIGKILL)
                        killed.update(worker=worker, keys=list(keys), pid=pid)
                time.sleep(0.05)

        killer = threading.Thread(target=kill_one_mid_run, daemon=True)
        killer.start()
        status = _tiny(tmp_path, repeats=2, jobs=2, cluster=cluster.scheduler_address,
                       progress=lambda done, total, reached: ends.append((done, reached)))
        killer.join(timeout=5)
    assert killed, "no worker was busy to kill"
    specs = plan_runs(["task-1"], 2, 0)
    assert status["runs"] == 4 and status["done"] == 4 and status["failed"] == [], status
    runs = tmp_path / "xp" / "runs"
    assert sorted(p.name for p in runs.iterdir() if p.suffix == ".json") == sorted(f"{s.name}.json" for s in specs)
    assert not list(runs.glob("*.part"))  # nothing half-written left
    assert [d for d, _ in ends] == [0, 1, 2, 3, 4]  # each run counted once
    lost = [k.split("-", 2)[2] for k in killed["keys"]]  # run-<token>-<name>
    for name in lost:  # the runs on the killed worker ran again, to the end
        run = json.loads((runs / f"{name}.json").read_text())
        assert run["targets_total"] == 6 and len(run["trajectory_sha256"]) == 64
    again = _tiny(tmp_path, repeats=2, jobs=2)  # resuming finds them all done
    assert again["skipped"] == 4 and again["done"] == 0
