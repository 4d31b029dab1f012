"""Navigation as five services over Zenoh: the same run as in one process, and what happens
when the advisors go away or get garbage."""

import json
import signal
import subprocess
import sys
import time

import pytest
from PIL import Image

from services.arbiter.run import run_task
from services.launch import child_env, spawn, stop
from shared import bus
from shared.config import Config
from shared.messages import AdviseReply, AdviseRequest, NodeStats, Point, ResetRequest, SimReply, decode, encode
from worlds import load_world
from worlds.render import MapCanvas

pytestmark = pytest.mark.integration

THREE = "8.709 6.13\n19.163 15.5\n6.21 3.1\n"


TARGETS = [(8.709, 6.13), (19.163, 15.5), (6.21, 3.1)]  # THREE, as numbers
OFF_MAP = (-50.0, -50.0)  # outside every wall: the advisors' sensed map shows it enclosed


def _over_zenoh_and_in_one_process(tmp_path, sets: list[str] = ()) -> tuple[dict, dict]:
    """The same short task (small-office, 3 simulated minutes of exploration, THREE and then a
    target off the map) as five services
    over Zenoh and in one process, under the same `--set`s: (remote result, local result)."""
    from shared.config import apply_overrides

    targets = tmp_path / "four.conf"
    targets.write_text(THREE + f"{OFF_MAP[0]} {OFF_MAP[1]}\n")
    out = tmp_path / "zenoh.json"
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    done = subprocess.run([sys.executable, "-m", "services.cli", "run", "small-office", "--targets", str(targets),
                           "--explore-minutes", "3", "--transport", "zenoh", "--json", str(out),
                           "--png", str(tmp_path / "zenoh.png"), *[a for item in sets for a in ("--set", item)]],
                          capture_output=True, text=True, timeout=240, env={**child_env(), "TMPDIR": str(scratch)})
    assert done.returncode == 0, done.stderr
    assert not list(scratch.glob("semaforr-run-*"))  # the services' parts are not left behind
    cfg = apply_overrides(Config(), ["explorer.minutes=3.0", *sets])
    return json.loads(out.read_text()), run_task(load_world("small-office"), cfg, [*TARGETS, OFF_MAP], seed=0)


def test_five_services_over_zenoh_reach_a_short_task_along_the_same_trajectory_as_in_one_process(tmp_path):
    remote, local = _over_zenoh_and_in_one_process(tmp_path)
    assert remote["transport"] == "zenoh" and local["transport"] == "local"
    assert remote["targets_reached"] >= 2
    # the arbiter process drew the run (services.arbiter.figure), at the world's picture size
    with Image.open(tmp_path / "zenoh.png") as img:
        assert img.format == "PNG" and img.size == MapCanvas(load_world("small-office"), areas=False).size
    assert remote["trajectory_sha256"] == local["trajectory_sha256"]
    assert remote["final_pose"] == local["final_pose"]
    assert remote["per_target"] == local["per_target"]
    # the target off the map: the arbiter asked the advisors, who keep the sensed map, and gave it up
    assert "no way to the target" in remote["per_target"][-1]["reason"] and remote["given_up_early"] == 1
    for key in ("decisions_by_tier", "skeleton", "travel_time_s", "distance_m", "exploration_time_s",
                "coverage_initial", "coverage_final"):
        assert remote[key] == local[key], key


def test_regions_that_keep_every_view_inside_them_plan_alike_over_zenoh_and_in_one_process(tmp_path):
    """`planner.region_visibility: views`: the explorer's and the arbiter's skeleton updates carry
    each region's visibility profile in place of its view, and the planner service reads them."""
    remote, local = _over_zenoh_and_in_one_process(tmp_path, ["planner.region_visibility=views",
                                                              "navigation.plan_ends=rules"])
    assert remote["trajectory_sha256"] == local["trajectory_sha256"]
    assert remote["per_target"] == local["per_target"]
    assert any(t["plan_rules"][1] == "visible" for t in local["per_target"])


CONVEYED = ["advisors.tier3.Conveyed.class=tests.fixtures.my_advisors:Conveyed", "advisors.tier3.Conveyed.weight=3"]


def test_an_advisor_that_reads_the_spatial_model_decides_alike_over_zenoh_and_in_one_process(tmp_path):
    """The model learned in travel reaches the advisors before the next advice in both wirings:
    the panel takes it directly in one process, `advisors/learned` hands it over Zenoh."""
    remote, local = _over_zenoh_and_in_one_process(tmp_path, CONVEYED)
    from shared.config import apply_overrides

    plain = run_task(load_world("small-office"), apply_overrides(Config(), ["explorer.minutes=3.0"]),
                     [*TARGETS, OFF_MAP], seed=0)
    assert local["trajectory_sha256"] != plain["trajectory_sha256"]  # the model-reading voter changed the run
    assert local["votes_won"].get("Conveyed", 0) > 0
    assert remote["trajectory_sha256"] == local["trajectory_sha256"]
    assert remote["per_target"] == local["per_target"]
    assert remote["spatial_model"] == local["spatial_model"] and local["spatial_model"]["trails"] == 4


def test_the_arbiter_pauses_while_the_advisors_are_gone_and_the_task_still_ends(tmp_path, endpoint, session_to):
    targets = tmp_path / "three.conf"
    targets.write_text(THREE)
    run = "no-advisors"
    # the arbiter waits bus.rejoin_timeout_s once for the lost advisors, then pauses without them
    common = ["--run", run, "--connect", endpoint, "--set", "navigation.actions_per_target=60",
              "--set", "bus.rejoin_timeout_s=3"]
    procs = [spawn(["simulator", "--world", "small-office", "--run", run, "--listen", endpoint])]
    try:
        s = session_to(endpoint)
        keys = bus.Keys(run)
        assert bus.wait_for_liveliness(s, keys.sim_alive, 60)
        procs.append(spawn(["planner", *common]))
        advisors = spawn(["advisors", *common])
        procs.append(advisors)
        assert bus.wait_for_liveliness(s, keys.advisors_alive, 60)
        seen = []
        sub = s.declare_subscriber(keys.arbiter_decision, lambda sample: seen.append(1))
        arbiter = spawn(["arbiter", "small-office", "--targets", str(targets), "--ablation",
                        "--json", str(tmp_path / "r.json"), *common])
        procs.append(arbiter)
        deadline = time.monotonic() + 60
        while len(seen) < 10 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(seen) >= 10, stop(arbiter)
        advisors.send_signal(signal.SIGKILL)
        arbiter.wait(timeout=120)  # bounded: without advice every decision is a pause that costs an action
        assert arbiter.returncode == 0, stop(arbiter)
        sub.undeclare()
        result = json.loads((tmp_path / "r.json").read_text())
        assert result["targets_total"] == 3
        assert result["decisions_without_advice"] > 0
        assert all(t["actions"] <= 60 for t in result["per_target"])
    finally:
        for p in reversed(procs):
            stop(p)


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
    target = Point(view.pose.x + 5.0, view.pose.y)  # 5 m straight down the empty corridor
    reply = decode(bus.request(s, keys.advisors_advise, encode(AdviseRequest(run, view.step, target)), 10.0),
                   AdviseReply)
    assert reply.ok and reply.step == view.step
    # The target is in sight and in reach, so Victory (second in tier 1, after Unwedge, which
    # has nothing to say at the start) mandates a step toward it: that settles the decision,
    # so the later rules are not consulted and no tier-3 advisor is asked to vote.
    assert [(r.advisor, r.mandate is not None) for r in reply.rulings] == [("Unwedge", False), ("Victory", True)]
    assert reply.rulings[-1].mandate.kind == "forward"
    assert reply.comments == []
    stats = decode(bus.request(s, keys.advisors_stats, b"", 10.0), NodeStats)
    assert stats.dropped == 4 and stats.served == 1


def test_the_decision_bench_over_zenoh_runs_both_wirings_to_the_same_trajectory_and_says_what_zenoh_costs(tmp_path):
    targets = tmp_path / "three.conf"
    targets.write_text(THREE)
    done = subprocess.run([sys.executable, "-m", "services.cli", "bench", "decide", "small-office", "--targets",
                           str(targets), "--minutes", "1", "--zenoh"],
                          capture_output=True, text=True, timeout=240, env=child_env())
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout[done.stdout.index("{"):])
    assert out["same_trajectory"] is True
    assert out["local"]["targets_reached"] == out["zenoh"]["targets_reached"] == 3
    assert out["local"]["decision_ms"]["n"] == out["zenoh"]["decision_ms"]["n"] > 0
    assert out["zenoh_wall_ratio"] == pytest.approx(out["zenoh"]["wall_time_s"] / out["local"]["wall_time_s"], abs=1e-3)
    assert "gone (liveliness lost)" not in done.stderr  # the explorer and the arbiter leave when done: no fault


def test_the_services_of_a_run_are_kept_where_the_placement_puts_them():
    """Every thread of each service (Zenoh's and numpy's, started after the process placed
    itself) runs where `shared.cpus.placement` says: the chain on one CPU, the advisors on
    another, the planner anywhere; with placement off, anywhere at all."""
    import os

    from services.launch import Plan, System
    from shared import cpus

    have = cpus.available()
    for mode in ("auto", "off"):
        system = System(Plan("small-office", placement=mode), names=("simulator", "planner", "advisors"))
        try:
            system.start()
            placed = cpus.placement(system.names, have, mode)
            for name, proc in system.procs.items():
                tids = os.listdir(f"/proc/{proc.pid}/task")
                masks = {tuple(sorted(os.sched_getaffinity(int(t)))) for t in tids}
                want = tuple(cpus.parse(placed[name])) if name in placed else tuple(have)
                assert masks == {want}, (mode, name, masks)
        finally:
            system.close()
        if mode == "auto" and len(have) >= 2:
            assert placed == {"simulator": str(have[0]), "advisors": str(have[1])}
