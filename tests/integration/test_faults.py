"""Faults with real processes and real signals: a service killed mid-run and started again with
the same command, and the simulator killed for good. Every wait is bounded.

The system runs as compose runs it (`services.faults.Drill`): the explorer, advisors and
arbiter are started with `--resume`, so the same command line serves a first start and a
restart. The run without a fault is the reference each faulted run is compared with.
"""

import signal

import pytest
from rerun.chunk import RrdReader

from services.faults import Drill, _travel_step
from shared.bag import read_bag

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    with Drill(out=tmp_path_factory.mktemp("reference"), run_id="ref", record=False) as d:
        done = d.wait_done()
    assert done["returncode"] == 0
    return done["result"]


def _faulted(tmp_path, name: str, sig, when: str, **kw):
    with Drill(out=tmp_path, run_id=f"kill-{name}", **kw) as d:
        d.wait_step(40 if when == "exploring" else _travel_step(d) + 30)
        killed = d.kill(name, sig)
        back = d.restart(name, killed)
        done = d.wait_done()
    assert done["returncode"] == 0, d.outputs
    return killed, back, done["result"]


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # that is the point: its writer was killed
def test_an_explorer_killed_while_exploring_resumes_the_same_exploration(tmp_path, reference):
    killed, back, result = _faulted(tmp_path, "explorer", signal.SIGKILL, "exploring", rrd=True)
    assert result["trajectory_sha256"] == reference["trajectory_sha256"]
    assert result["targets_reached"] == reference["targets_reached"]
    fault = [f for f in result["faults"] if f["service"] == "explorer"]
    assert fault and fault[0]["back_after_s"] is not None and fault[0]["lost_at_step"] >= 40
    # nothing recorded is lost: the killed explorer's .rrd (no footer) is kept and reads back, the
    # restarted one writes beside it, and the bus recording shows the gap
    chunks = RrdReader(str(tmp_path / "explorer.rrd")).stream().collect()
    assert len(chunks) > 0
    assert RrdReader(str(tmp_path / "explorer.1.rrd")).store().schema().entity_paths()
    gone = [s for s in read_bag(tmp_path / "run.mcap") if s.kind == "liveliness"
            and s.key.endswith("explorer/alive") and s.payload == b"delete"]
    assert gone, "the recording shows the explorer going"


def test_advisors_killed_mid_travel_come_back_with_their_memory_and_the_run_is_unchanged(tmp_path, reference):
    killed, back, result = _faulted(tmp_path, "advisors", signal.SIGKILL, "travelling")
    assert result["trajectory_sha256"] == reference["trajectory_sha256"]
    assert result["decisions_without_advice"] == 0  # the robot waited; it did not pause
    assert [f["service"] for f in result["faults"]] == ["advisors"]


def test_a_planner_stopped_mid_travel_is_sent_the_skeleton_again_and_the_run_is_unchanged(tmp_path, reference):
    killed, back, result = _faulted(tmp_path, "planner", signal.SIGTERM, "travelling")
    assert result["trajectory_sha256"] == reference["trajectory_sha256"]
    assert [f["service"] for f in result["faults"]] == ["planner"]


def test_an_arbiter_killed_mid_travel_takes_the_task_up_from_its_journal(tmp_path, reference):
    killed, back, result = _faulted(tmp_path, "arbiter", signal.SIGKILL, "travelling")
    resumed = result["resumed"]
    assert resumed["at_step"] >= killed["step"] and resumed["views_rebuilt"] == resumed["at_step"] + 1
    # the plan of the target it was on and its random state come back too: the same run
    for key in ("trajectory_sha256", "targets_reached", "decisions_by_tier", "exploration_time_s",
                "coverage_initial", "final_pose"):
        assert result[key] == reference[key], key
    assert [(t["reached"], t["actions"], t["waypoints"]) for t in result["per_target"]] == \
        [(t["reached"], t["actions"], t["waypoints"]) for t in reference["per_target"]]


def test_a_simulator_killed_for_good_ends_every_service_with_a_clear_error(tmp_path):
    with Drill(out=tmp_path, run_id="kill-sim", rejoin_s=2.0, record=False) as d:
        d.wait_step(_travel_step(d) + 10)
        d.kill("simulator", signal.SIGKILL)
        codes = {}
        for name in ("arbiter", "advisors", "planner"):
            codes[name] = d.procs[name].wait(30)  # rejoin 2 s + the request timeout at most
        outputs = {name: d.stop(name) for name in codes}
    assert codes == {"arbiter": 3, "advisors": 3, "planner": 3}, outputs
    assert "the simulator is gone" in outputs["arbiter"]
    assert all("Traceback" not in out for out in outputs.values()), outputs
