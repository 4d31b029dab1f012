"""The README's main job, run as a user runs it, and its recording read back."""

import json
import subprocess
import sys

import pytest
from rerun.chunk import RrdReader

from services.launch import child_env

pytestmark = pytest.mark.integration


def test_main_job_runs_five_services_and_writes_one_recording_with_votes_and_plans(tmp_path):
    rrd = tmp_path / "up.rrd"
    targets = tmp_path / "two.conf"
    targets.write_text("6.21 3.1\n16.426 6.002\n")
    done = subprocess.run([sys.executable, "-m", "services.cli", "up", "--world", "small-office", "--minutes", "3",
                           "--targets", str(targets), "--rrd", str(rrd)],
                          capture_output=True, text=True, timeout=240, cwd=tmp_path, env=child_env())
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout[: done.stdout.rindex("}") + 1])
    assert summary["transport"] == "zenoh" and summary["targets_total"] == 2
    assert summary["targets_reached"] >= 1 and summary["skeleton"]["vertices"] > 5
    assert summary["decisions_without_advice"] == 0
    store = RrdReader(str(rrd)).store()  # refuses a file without a footer: every node closed cleanly
    schema = store.schema()
    paths = set(schema.entity_paths())
    timelines = {str(c) for c in schema.index_columns()}
    assert any("step" in t for t in timelines) and any("sim_time" in t for t in timelines)
    assert {"/world/walls", "/world/robot", "/world/robot/scan", "/world/robot/trail", "/model/regions",
            "/model/passages", "/plan/waypoints", "/plan/target", "/arbiter/votes", "/arbiter/events"} <= paths
