"""The README's main job, run as a user runs it, and its recording read back."""

import json
import subprocess
import sys

import pytest
from rerun.chunk import RrdReader

from services.cli import child_env

pytestmark = pytest.mark.integration


def test_main_job_writes_a_recording_with_walls_robot_scans_and_the_skeleton(tmp_path):
    rrd = tmp_path / "up.rrd"
    done = subprocess.run([sys.executable, "-m", "services.cli", "up", "--minutes", "2", "--rrd", str(rrd)],
                          capture_output=True, text=True, timeout=180, cwd=tmp_path,
                          env=child_env())
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout[: done.stdout.rindex("}") + 1])
    assert summary["exploration"]["decisions"] > 50 and summary["exploration"]["skeleton"]["vertices"] > 5
    assert summary["plan"]["ok"]  # the planner process planned on the explorer's skeleton
    store = RrdReader(str(rrd)).store()  # refuses a file without a footer: the node closed cleanly
    schema = store.schema()
    paths = set(schema.entity_paths())
    timelines = {str(c) for c in schema.index_columns()}
    assert any("step" in t for t in timelines) and any("sim_time" in t for t in timelines)
    assert {"/world/walls", "/world/robot", "/world/robot/scan", "/world/robot/trail", "/model/regions",
            "/model/passages", "/plan/waypoints"} <= paths
