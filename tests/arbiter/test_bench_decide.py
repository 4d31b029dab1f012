"""`semaforr bench decide --repeats N`: the wirings run N times, alternating, and the pair of
median ratio is reported, so a machine whose speed drifts does not decide the figure; and each
decision's fastest in-process run gives the steady figure."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_a_bench_repeated_lists_every_run_and_reports_the_median_one():
    done = subprocess.run([sys.executable, "-m", "services.cli", "bench", "decide", "small-office", "--targets",
                           "task-1", "--minutes", "0.5", "--repeats", "3"],
                          cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout[done.stdout.index("{"):])
    walls = [p["local_wall_s"] for p in out["pairs"]]
    assert len(walls) == 3 and out["same_trajectory_every_pair"] is True
    assert out["local"]["wall_time_s"] == sorted(walls)[1]  # without --zenoh: the run of median wall time
    assert out["local"]["decision_ms"]["n"] > 0
    # the three runs are one trajectory: each decision's fastest run is no slower than any run, so
    # neither is the median over decisions
    steady = out["decision_ms_steady"]
    assert steady["runs"] == 3 and steady["n"] == out["local"]["decision_ms"]["n"]
    assert 0 < steady["median"] <= min(p["local_decision_median_ms"] for p in out["pairs"])
