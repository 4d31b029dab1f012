"""Navigation as five services over Zenoh: the same run as in one process, and what happens
when the advisors go away or get garbage."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from services.advisors.base import action_set
from services.arbiter.run import run_task
from services.cli import child_env
from shared import bus
from shared.config import Config
from shared.messages import AdviseReply, AdviseRequest, NodeStats, Point, ResetRequest, SimReply, decode, encode
from worlds import load_world

pytestmark = pytest.mark.integration

THREE = "8.709 6.13\n19.163 15.5\n6.21 3.1\n"


def test_five_services_over_zenoh_reach_a_short_task_along_the_same_trajectory_as_in_one_process(tmp_path):
    targets = tmp_path / "three.conf"
    targets.write_text(THREE)
    out = tmp_path / "zenoh.json"
    done = subprocess.run([sys.executable, "-m", "services.cli", "run", "small-office", "--targets", str(targets),
                           "--explore-minutes", "3", "--transport", "zenoh", "--json", str(out)],
                          capture_output=True, text=True, timeout=240, env=child_env())
    assert done.returncode == 0, done.stderr
    remote = json.loads(out.read_text())
    cfg = Config()
    cfg.explorer.minutes = 3.0
    world = load_world("small-office")
    local = run_task(world, cfg, [(8.709, 6.13), (19.163, 15.5), (6.21, 3.1)], seed=0)
    assert remote["transport"] == "zenoh" and local["transport"] == "local"
    assert remote["targets_reached"] >= 2
    assert remote["trajectory_sha256"] == local["trajectory_sha256"]
    assert remote["final_pose"] == local["final_pose"]
    assert remote["per_target"] == local["per_target"]
    for key in ("decisions_by_tier", "skeleton", "travel_time_s", "distance_m", "exploration_time_s",
                "coverage_initial", "coverage_final"):
        assert remote[key] == local[key], key


def _spawn(*argv):
    return subprocess.Popen([sys.executable, "-m", "services.cli", *argv], env=child_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _stop(proc):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
    return proc.stdout.read() if proc.stdout else ""


def test_the_arbiter_pauses_while_the_advisors_are_gone_and_the_task_still_ends(tmp_path, endpoint, session_to):
    targets = tmp_path / "three.conf"
    targets.write_text(THREE)
    run = "no-advisors"
    common = ["--run", run, "--connect", endpoint, "--set", "navigation.actions_per_target=60"]
    procs = [_spawn("simulator", "--world", "small-office", "--run", run, "--listen", endpoint)]
    try:
        s = session_to(endpoint)
        keys = bus.Keys(run)
        assert bus.wait_for_liveliness(s, keys.sim_alive, 60)
        procs.append(_spawn("planner", *common))
        advisors = _spawn("advisors", *common)
        procs.append(advisors)
        assert bus.wait_for_liveliness(s, keys.advisors_alive, 60)
        seen = []
        sub = s.declare_subscriber(keys.arbiter_decision, lambda sample: seen.append(1))
        arbiter = _spawn("arbiter", "small-office", "--targets", str(targets), "--ablation",
                         "--json", str(tmp_path / "r.json"), *common)
        procs.append(arbiter)
        deadline = time.monotonic() + 60
        while len(seen) < 10 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(seen) >= 10, _stop(arbiter)
        advisors.send_signal(signal.SIGKILL)
        arbiter.wait(timeout=120)  # bounded: without advice every decision is a pause that costs an action
        assert arbiter.returncode == 0, _stop(arbiter)
        sub.undeclare()
        result = json.loads((tmp_path / "r.json").read_text())
        assert result["targets_total"] == 3
        assert result["decisions_without_advice"] > 0
        assert all(t["actions"] <= 60 for t in result["per_target"])
    finally:
        for p in reversed(procs):
            _stop(p)


def test_a_malformed_advise_request_is_counted_and_the_advisors_keep_serving(endpoint, session_to, start_service):
    run = "garbage"
    start_service("simulator", "--world", "corridor", "--run", run, "--listen", endpoint)
    s = session_to(endpoint)
    keys = bus.Keys(run)
    assert bus.wait_for_liveliness(s, keys.sim_alive, 60)
    start_service("advisors", "--run", run, "--connect", endpoint)
    assert bus.wait_for_liveliness(s, keys.advisors_alive, 60)
    for garbage in (b"", b"\xc1\xff", encode(AdviseRequest(run, 0, Point(1.0, 1.0)))[:-3],
                    encode(ResetRequest(run))):
        reply = decode(bus.request(s, keys.advisors_advise, garbage, 10.0), AdviseReply)
        assert not reply.ok and "malformed" in reply.error
    view = decode(bus.request(s, keys.sim_reset, encode(ResetRequest(run)), 10.0), SimReply).view
    target = Point(view.pose.x + 5.0, view.pose.y)
    reply = decode(bus.request(s, keys.advisors_advise, encode(AdviseRequest(run, view.step, target)), 10.0),
                   AdviseReply)
    assert reply.ok and reply.step == view.step
    tier1 = [e.name for e in Config().advisors.tier1]
    names = [r.advisor for r in reply.rulings]
    assert names == tier1[:len(names)]  # in order, up to the rule that decides
    if reply.rulings[-1].mandate is not None and len(names) < len(tier1):
        assert reply.comments == []  # a tier-1 mandate settles it: no vote needed
    else:
        assert [c.advisor for c in reply.comments] == [e.name for e in Config().advisors.tier3]
        n = len(action_set(Config().actions))
        assert all(len(np.frombuffer(c.values, dtype="<f8")) == n for c in reply.comments)  # one per action
    stats = decode(bus.request(s, keys.advisors_stats, b"", 10.0), NodeStats)
    assert stats.dropped == 4 and stats.served == 1
