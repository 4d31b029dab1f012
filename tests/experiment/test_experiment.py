"""The experiment harness: a tiny experiment end to end, resuming, and the significance test."""

import json
import math
import subprocess
import sys

import pytest

from services.cli import child_env
from services.experiment.report import paired_p, write_report

pytestmark = pytest.mark.integration


def test_a_tiny_experiment_runs_end_to_end_resumes_without_redoing_runs_and_reports_the_same(tmp_path):
    out = tmp_path / "xp"
    argv = [sys.executable, "-m", "services.cli", "experiment", "corridor", "--tasks", "task-1", "--repeats", "1",
            "--explore-minutes", "1", "--jobs", "2", "--out", str(out)]
    first = subprocess.run(argv, capture_output=True, text=True, timeout=300, env=child_env())
    assert first.returncode == 0, first.stderr
    status = json.loads(first.stdout)
    assert status["runs"] == 2 and status["done"] == 2 and status["failed"] == []
    runs = sorted(p.name for p in (out / "runs").glob("*.json"))
    assert runs == ["semaforr--task-1--r0.json", "semaforr-a--task-1--r0.json"]
    tables = (out / "tables.md").read_text()
    again = subprocess.run(argv, capture_output=True, text=True, timeout=300, env=child_env())
    assert json.loads(again.stdout)["skipped"] == 2 and json.loads(again.stdout)["done"] == 0
    assert (out / "tables.md").read_text() == tables  # the same run files, the same tables
    rows = [line for line in tables.splitlines() if line.startswith("| Success rate")]
    assert rows and "70.60" in rows[0]  # the paper's figure beside ours
    from PIL import Image

    with Image.open(out / "success_by_target.png") as png:
        assert png.size[0] > 400 and png.getcolors(100000) and len(png.getcolors(100000)) > 3  # drawn, not blank
    for name in ("table2.csv", "table3.csv"):
        header = (out / name).read_text().splitlines()[0].split(",")
        assert header[:5] == ["figure", "semaforr_a_mean", "semaforr_a_sd", "semaforr_mean", "semaforr_sd"]


def _run(nav, task, rep, success):
    return {"navigator": nav, "task": task, "repeat": rep, "success_rate": success}


def test_the_signed_rank_test_agrees_with_the_hand_computed_case():
    # six pairs, SemaFORR ahead in every one by different margins: the exact two-sided p is
    # 2 / 2**6 = 0.03125 (only the all-positive and all-negative sign patterns are as extreme)
    runs = []
    for k, (a, b) in enumerate([(0.9, 0.5), (0.8, 0.6), (0.95, 0.4), (0.7, 0.65), (0.85, 0.55), (0.9, 0.75)]):
        runs += [_run("semaforr", f"t{k}", 0, a), _run("semaforr-a", f"t{k}", 0, b)]
    assert math.isclose(paired_p(runs, "success_pct"), 0.03125, rel_tol=1e-9)
    same = [_run(n, "t", k, 0.5) for n in ("semaforr", "semaforr-a") for k in range(3)]
    assert paired_p(same, "success_pct") == 1.0


def test_a_report_of_an_empty_folder_says_so(tmp_path):
    with pytest.raises(FileNotFoundError, match="no run files"):
        write_report(tmp_path)
