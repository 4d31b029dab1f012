"""Record a run of the five services, then run single services against the recording.

A live run over Zenoh is recorded to MCAP (`semaforr run --record`). Replaying its views to an
explorer that only follows them rebuilds the same skeleton versions; the advisors and the
arbiter against the recording (the replay standing in for the simulator and the planner)
make the recorded decisions. Every service is its own OS process on loopback.
"""

import json
import signal
import subprocess
import sys
import time

import pytest

from services.launch import child_env, free_port, spawn, stop
from shared.bag import bag_info, read_bag
from shared import bus
from shared.messages import DecisionRecord, SkeletonUpdate, View, decode

pytestmark = pytest.mark.integration

MINUTES = "2"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A live run of the five services, recorded (`semaforr run --transport zenoh --record`)."""
    d = tmp_path_factory.mktemp("recorded")
    done = subprocess.run([sys.executable, "-m", "services.cli", "run", "small-office", "--targets", "task-1",
                           "--transport", "zenoh", "--explore-minutes", MINUTES, "--run", "rec1",
                           "--record", str(d / "run.mcap"), "--json", str(d / "run.json"),
                           "--explorer-json", str(d / "explorer.json")],
                          env=child_env(), capture_output=True, text=True, timeout=300, cwd=d)
    assert done.returncode == 0, done.stderr[-3000:]
    return d


def _of(path, name, cls):
    return [decode(s.payload, cls) for s in read_bag(path) if s.key.endswith(name)]


def test_a_recording_holds_every_published_key_of_the_run(recorded):
    info = bag_info(recorded / "run.mcap")
    assert info["run_id"] == "rec1"
    keys = {k.split("rec1/", 1)[1] for k in info["per_key"]}
    assert {"sim/view", "sim/world", "explorer/skeleton", "planner/plans", "arbiter/decision",
            "arbiter/result", "sim/alive", "arbiter/alive"} <= keys
    result = json.loads((recorded / "run.json").read_text())
    decisions = _of(recorded / "run.mcap", "arbiter/decision", DecisionRecord)
    assert len(decisions) == sum(result["decisions_by_tier"].values())


def test_replayed_views_rebuild_the_same_skeleton_in_an_explorer_that_follows(recorded, tmp_path):
    ep = f"tcp/127.0.0.1:{free_port()}"
    replay = spawn(["replay", str(recorded / "run.mcap"), "--only", "sim/world,sim/view", "--lockstep",
                            "--wait-for", "explorer,recorder", "--listen", ep])
    rec = spawn(["record", "--run", "rec1", "--connect", ep, "--out", str(tmp_path / "follow.mcap")])
    try:
        explorer = subprocess.run([sys.executable, "-m", "services.cli", "explorer", "--follow", "--exit", "--run",
                                   "rec1", "--connect", ep, "--minutes", MINUTES, "--json", str(tmp_path / "f.json")],
                                  env=child_env(), capture_output=True, text=True, timeout=120)
        assert explorer.returncode == 0, explorer.stderr[-3000:]
        replay.wait(60)
    finally:
        replay_out = stop(replay)
        stop(rec)
    assert replay.returncode == 0, replay_out
    summary = json.loads((tmp_path / "f.json").read_text())
    assert summary["followed"] and summary["divergences"] == 0
    live_summary = json.loads((recorded / "explorer.json").read_text())
    for key in ("grid_sha256", "passages", "decisions", "skeleton", "distance_m"):
        assert summary[key] == live_summary[key], key  # the same passage grid, passages and skeleton
    live = _of(recorded / "run.mcap", "explorer/skeleton", SkeletonUpdate)
    again = _of(tmp_path / "follow.mcap", "explorer/skeleton", SkeletonUpdate)
    assert [m.version for m in again] == [m.version for m in live] and live[-1].final
    assert again == live  # same versions, regions, edges, views at the regions' centres


def _arbiter_against_the_recording(recorded, tmp_path, serve: str, live_services: list[str]):
    """The arbiter (and `live_services`) live, the replay standing in for `serve`, a recorder on
    the replay's bus; (the replay's summary, the recorded result, the result again)."""
    ep = f"tcp/127.0.0.1:{free_port()}"
    replay = spawn(["replay", str(recorded / "run.mcap"), "--serve", serve, "--only",
                            "sim/world,sim/view,explorer/skeleton", "--lockstep",
                            "--wait-for", ",".join([*live_services, "arbiter", "recorder"]), "--listen", ep])
    others = [spawn(["record", "--run", "rec1", "--connect", ep, "--out", str(tmp_path / "again.mcap")])]
    others += [spawn([name, "--run", "rec1", "--connect", ep]) for name in live_services]
    try:
        arbiter = subprocess.run([sys.executable, "-m", "services.cli", "arbiter", "small-office", "--targets",
                                  "task-1", "--run", "rec1", "--connect", ep, "--json", str(tmp_path / "a.json")],
                                 env=child_env(), capture_output=True, text=True, timeout=180)
        assert arbiter.returncode == 0, arbiter.stderr[-3000:]
        replay.wait(60)
    finally:
        replay_out = stop(replay)
        for proc in others:
            stop(proc)
    assert replay.returncode == 0, replay_out
    return (json.loads(replay_out.strip().splitlines()[-1]), json.loads((recorded / "run.json").read_text()),
            json.loads((tmp_path / "a.json").read_text()))


def test_advisors_and_arbiter_against_a_recording_make_the_recorded_decisions(recorded, tmp_path):
    summary, live, again = _arbiter_against_the_recording(recorded, tmp_path, "sim,planner", ["advisors"])
    assert summary["divergences"] == []
    for key in ("trajectory_sha256", "targets_reached", "decisions_by_tier", "final_pose", "per_target"):
        assert again[key] == live[key], key
    assert _of(tmp_path / "again.mcap", "arbiter/decision", DecisionRecord) == \
        _of(recorded / "run.mcap", "arbiter/decision", DecisionRecord)


def test_the_arbiter_alone_against_a_recording_makes_the_recorded_decisions(recorded, tmp_path):
    """The replay stands in for the simulator, the planner and the advisors (their recorded
    answers): the arbiter is the only live service."""
    summary, live, again = _arbiter_against_the_recording(recorded, tmp_path, "sim,planner,advisors", [])
    for key in ("trajectory_sha256", "decisions_by_tier", "final_pose", "per_target"):
        assert again[key] == live[key], key


def test_a_recording_converts_to_a_rerun_file(recorded, tmp_path):
    from rerun.chunk import RrdReader

    out = tmp_path / "run.rrd"
    done = subprocess.run([sys.executable, "-m", "services.cli", "rrd", str(recorded / "run.mcap"), "--out", str(out),
                           "--world", "small-office"], env=child_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    counts = json.loads(done.stdout.splitlines()[0])
    assert counts["views"] > 100 and counts["decisions"] > 10 and counts["malformed"] == 0
    paths = {str(p) for p in RrdReader(str(out)).store().schema().entity_paths()}
    assert {"/world/robot", "/world/walls", "/model/regions", "/arbiter/events", "/bus/liveliness"} <= paths


def test_a_recorder_killed_mid_run_leaves_a_file_the_tools_still_read(tmp_path, session_to):
    """SIGKILL: no footer, no summary; everything in the finished chunks reads back."""
    from mcap.stream_reader import StreamReader

    ep = f"tcp/127.0.0.1:{free_port()}"
    sim = spawn(["simulator", "--world", "small-office", "--run", "k1", "--listen", ep])
    rec = spawn(["record", "--run", "k1", "--connect", ep, "--out", str(tmp_path / "k.mcap")])
    try:
        assert bus.wait_for_liveliness(session_to(ep), bus.Keys("k1").recorder_alive, 30)
        time.sleep(0.5)
        wander = subprocess.run([sys.executable, "-m", "services.cli", "wander", "--run", "k1", "--connect", ep,
                                 "--steps", "400"], env=child_env(), capture_output=True, text=True, timeout=120)
        assert wander.returncode == 0, wander.stderr[-2000:]
        time.sleep(1.0)  # the recorder flushes finished chunks twice a second
        rec.send_signal(signal.SIGKILL)
        rec.wait(10)
    finally:
        stop(rec)
        stop(sim)
    views = [s for s in read_bag(tmp_path / "k.mcap") if s.key.endswith("sim/view")]
    assert len(views) >= 300  # at most the last 64 kB chunk (~24 views) is lost
    steps = [decode(s.payload, View).step for s in views]
    assert steps == list(range(len(steps)))
    # the mcap package's own stream reader reads it too, up to the cut
    with open(tmp_path / "k.mcap", "rb") as f:
        n = 0
        try:
            for _ in StreamReader(f).records:
                n += 1
        except Exception:
            pass
    assert n > len(views)
