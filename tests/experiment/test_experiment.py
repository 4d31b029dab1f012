"""The experiment harness: a tiny experiment end to end, resuming, and the significance test."""

import json
import math
import subprocess
import sys

import pytest

from services.launch import child_env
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
    run = json.loads((out / "runs" / "semaforr--task-1--r0.json").read_text())
    assert all(isinstance(t["reachable"], bool) for t in run["per_target"]) and 0.0 <= run["spl"] <= 1.0
    tables = (out / "tables.md").read_text()
    again = subprocess.run(argv, capture_output=True, text=True, timeout=300, env=child_env())
    assert json.loads(again.stdout)["skipped"] == 2 and json.loads(again.stdout)["done"] == 0
    assert (out / "tables.md").read_text() == tables  # the same run files, the same tables
    rows = [line for line in tables.splitlines() if line.startswith("| Success rate")]
    assert rows and "70.60" in rows[0]  # the paper's figure beside ours
    from PIL import Image

    for name in ("success_by_target", "time_by_target", "coverage_over_time", "coverage_heat_map", "skeleton",
                 "plan"):
        with Image.open(out / f"{name}.png") as png:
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


def test_the_runs_to_look_at_first_are_those_that_reached_the_smallest_share_of_what_they_could_reach(tmp_path):
    from services.experiment.report import worst_markdown, worst_runs

    def run(nav, rep, got, of, travel):
        return {"navigator": nav, "task": "/x/task-1.conf", "repeat": rep, "seed": rep, "targets_reached": got,
                "targets_total": 40, "reached_of_reachable": got, "targets_reachable": of, "travel_time_s": travel}

    runs = [run("semaforr", 0, 38, 38, 900.0), run("semaforr", 1, 36, 38, 950.0), run("semaforr", 2, 36, 38, 990.0),
            run("semaforr", 3, 30, 30, 700.0), run("semaforr-a", 0, 37, 40, 800.0)]
    # 36 of 38 twice: the longer travel first; 30 of 30 (all it could reach) is not among the worst
    assert [r["repeat"] for r in worst_runs(runs, "semaforr")] == [2, 1, 0]
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "semaforr--task-1--r2.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    rows = [line for line in worst_markdown(runs, tmp_path) if line.startswith("| SemaFORR")]
    assert rows[0].startswith("| SemaFORR | `semaforr--task-1--r2` | task-1 | 2 (2) | 36 of 38 | 990 |")
    assert rows[0].endswith("[semaforr--task-1--r2.png](runs/semaforr--task-1--r2.png) |")
    assert rows[1].endswith("| - |")  # not drawn
    assert [r.split(" | ")[1] for r in rows if r.startswith("| SemaFORR-A")] == ["`semaforr-a--task-1--r0`"]


def test_a_report_of_an_empty_folder_says_so(tmp_path):
    with pytest.raises(FileNotFoundError, match="no run files"):
        write_report(tmp_path)


def test_the_shortest_way_goes_round_a_wall_and_scores_spl():
    import numpy as np

    from services.experiment.spl import Geodesics, score_run, spl_term
    from worlds.model import StartPose, World

    # a 10 x 4 m room, a wall from the floor to 2.6 m high at x = 5: the body (0.8 m) passes above it
    segs = np.array([[0, 0, 10, 0], [10, 0, 10, 4], [10, 4, 0, 4], [0, 4, 0, 0], [5, 0, 5, 2.6]], dtype=float)
    world = World("wall", segs, StartPose(1.0, 1.0, 0.0), (0, 0, 10, 4))
    geo = Geodesics(world, 0.4, 1.0)
    # round the wall's end: (1, 1) -> (5, 3.3) -> within 1 m of (9, 1); straight line 8 m
    by_hand = math.dist((1, 1), (5, 3.3)) + math.dist((5, 3.3), (9, 1)) - 1.0
    l = geo.shortest((1.0, 1.0), (9.0, 1.0))
    assert by_hand - 0.3 <= l <= by_hand * 1.09  # 8-connected cells: a little longer, never much shorter
    assert geo.shortest((1.0, 1.0), (1.5, 1.0)) == 0.0  # already within the success radius
    assert spl_term(True, 7.0, 14.0) == 0.5 and spl_term(False, 7.0, 7.0) == 0.0 and spl_term(True, 7.0, 3.0) == 1.0
    run = {"per_target": [{"target": [9.0, 1.0], "start": [1.0, 1.0], "reached": True, "distance_m": 2 * l},
                          {"target": [5.0, 1.0], "start": [9.0, 1.0], "reached": False, "distance_m": 3.0},
                          {"target": [50.0, 50.0], "start": [9.0, 1.0], "reached": False, "distance_m": 3.0}]}
    score_run(run, geo)
    assert [t["reachable"] for t in run["per_target"]] == [True, True, False]  # a wall's side is within 1 m
    assert run["targets_reachable"] == 2 and run["success_rate_reachable"] == 0.5
    assert run["spl"] == 0.25  # (0.5 + 0) / 2 over the reachable targets; the one off the map has no l


def test_bench_all_prints_every_micro_figure_in_one_table(tmp_path):
    out = tmp_path / "bench.json"
    argv = [sys.executable, "-m", "services.cli", "bench", "all", "corridor", "--minutes", "1", "--no-zenoh",
            "--json", str(out)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, env=child_env())
    assert done.returncode == 0, done.stderr
    rows = {r["figure"]: r for r in json.loads(out.read_text())["rows"]}
    for figure in ("laser scan, median", "exploration speed", "plan on the skeleton, median",
                   "plan on the grid baseline, median", "decision (advisors + arbiter), median",
                   "peak memory of a run (max resident set)"):
        assert figure in rows and float(rows[figure]["value"]) > 0, figure
        assert f"| {figure} |" in done.stdout


def test_an_experiment_over_zenoh_gives_the_runs_and_pictures_of_the_in_process_one(tmp_path):
    common = [sys.executable, "-m", "services.cli", "experiment", "corridor", "--tasks", "task-1", "--repeats", "1",
              "--explore-minutes", "1", "--jobs", "2", "--png"]
    for transport in ("local", "zenoh"):
        done = subprocess.run([*common, "--transport", transport, "--out", str(tmp_path / transport)],
                              capture_output=True, text=True, timeout=300, env=child_env())
        assert done.returncode == 0, done.stderr
    for name in ("semaforr--task-1--r0.json", "semaforr-a--task-1--r0.json"):
        local, zenoh = (json.loads((tmp_path / t / "runs" / name).read_text()) for t in ("local", "zenoh"))
        assert zenoh["transport"] == "zenoh" and local["transport"] == "local"
        assert zenoh["trajectory_sha256"] == local["trajectory_sha256"]
        assert zenoh["per_target"] == local["per_target"]  # reachability, SPL, plans and directions too
        # drawn by the arbiter process over Zenoh, and by a cluster worker in one process: the same picture
        local_png, zenoh_png = ((tmp_path / t / "runs" / name.replace(".json", ".png")).read_bytes()
                                for t in ("local", "zenoh"))
        assert local_png[:8] == b"\x89PNG\r\n\x1a\n" and local_png == zenoh_png
    assert not list((tmp_path / "zenoh" / "runs").glob("*.part"))  # nothing half-written left behind
    tables = (tmp_path / "zenoh" / "tables.md").read_text()
    section = tables[tables.index("## The runs that reached fewest"):]
    for name in ("semaforr--task-1--r0", "semaforr-a--task-1--r0"):  # each navigator's run, linked to its picture
        assert f"[{name}.png](runs/{name}.png)" in section


def test_a_tasks_runs_come_together_so_the_scorer_computes_its_targets_ways_once():
    from services.experiment.runner import plan_runs
    from services.experiment.spl import KEEP

    specs = plan_runs(["list-1", "list-2", "list-3"], 4, 10)
    assert len(specs) == 3 * 4 * 2 and len({s.name for s in specs}) == len(specs)
    tasks = [s.task for s in specs]
    # each task's 8 runs in one block: its targets' fields, computed for its first run, are kept
    # (the newest KEEP) until its last; repetition r still runs with seed 10 + r
    assert tasks == sorted(tasks, key=["list-1", "list-2", "list-3"].index)
    assert all(s.seed == 10 + s.repeat for s in specs) and KEEP >= 41  # the paper's lists have 41 entries
    assert [(s.navigator, s.repeat) for s in specs[:4]] == [("semaforr", 0), ("semaforr-a", 0), ("semaforr", 1),
                                                            ("semaforr-a", 1)]


def assert_drawn_and_rebuilt(out, name: str, table: str) -> None:
    """OUT/NAME.png is a drawn figure, and `semaforr report OUT` writes OUT/NAME.md again, the same."""
    from PIL import Image

    with Image.open(out / f"{name}.png") as png:
        assert png.size[0] > 400 and len(png.getcolors(100000)) > 3
    rebuilt = subprocess.run([sys.executable, "-m", "services.cli", "report", str(out)], capture_output=True,
                             text=True, timeout=300, env=child_env())
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert (out / f"{name}.md").read_text() == table


def test_a_sweep_of_exploration_lengths_runs_semaforr_a_once_and_compares_each_length_with_it(tmp_path):
    out = tmp_path / "sweep"
    argv = [sys.executable, "-m", "services.cli", "experiment", "corridor", "--tasks", "task-1", "--repeats", "1",
            "--explore-minutes", "0.5", "1", "--jobs", "2", "--out", str(out)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, env=child_env())
    assert done.returncode == 0, done.stderr
    status = json.loads(done.stdout)
    # the first length runs both navigators; the second gets SemaFORR-A's run from it and runs SemaFORR only
    assert [(s["explore_minutes"], s["done"], s["semaforr_a_runs_shared"]) for s in status["experiments"]] == \
        [(0.5, 2, 0), (1.0, 1, 1)]
    short, long_ = (json.loads((out / f"explore-{m}min" / "runs" / "semaforr--task-1--r0.json").read_text())
                    for m in ("0.5", "1"))
    assert short["exploration_time_s"] <= 30.5 < long_["exploration_time_s"] <= 60.5
    # the shared SemaFORR-A run is the run a fresh experiment at that length makes
    fresh = tmp_path / "fresh"
    again = subprocess.run([*argv[:argv.index("--explore-minutes")], "--explore-minutes", "1", "--jobs", "2",
                            "--out", str(fresh)], capture_output=True, text=True, timeout=300, env=child_env())
    assert again.returncode == 0, again.stderr
    copied, made = (json.loads((d / "runs" / "semaforr-a--task-1--r0.json").read_text())
                    for d in (out / "explore-1min", fresh))
    assert copied["trajectory_sha256"] == made["trajectory_sha256"] and copied["per_target"] == made["per_target"]
    table = (out / "exploration.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| 0.5 |") or line.startswith("| 1 |")]
    reached = f"{short['targets_reached']} of {short['targets_reachable']}"
    assert len(rows) == 2 and rows[0].split(" | ")[2] == reached  # each row: one run a navigator, one pair
    assert all(r.split(" | ")[8] in ("0 of 1", "1 of 1") for r in rows)
    assert float(rows[0].split(" | ")[1]) == round(100 * short["coverage_initial"], 2)
    csv_rows = (out / "exploration.csv").read_text().splitlines()
    assert csv_rows[0].startswith("explore_minutes,") and [r.split(",")[0] for r in csv_rows[1:]] == ["0.5", "1"]
    total = float(csv_rows[2].split(",")[7])
    assert math.isclose(total, long_["travel_time_s"] + long_["exploration_time_s"], abs_tol=1e-3)
    # the report rebuilds the same summary from the run files
    assert_drawn_and_rebuilt(out, "exploration", table)


def test_a_sweep_refuses_a_length_that_is_not_positive_or_given_twice(tmp_path):
    for lengths, why in ((["5", "0"], "each length must be > 0, got 0"), (["5", "5"], "a length is given twice")):
        done = subprocess.run([sys.executable, "-m", "services.cli", "experiment", "corridor", "--tasks", "task-1",
                               "--explore-minutes", *lengths, "--out", str(tmp_path / "x")],
                              capture_output=True, text=True, timeout=120, env=child_env())
        assert done.returncode == 2 and why in done.stderr
        assert not (tmp_path / "x").exists()


def test_the_travel_so_far_starts_at_semaforrs_exploration_and_shows_where_the_time_it_saves_is_saved_and_what_is_reached():
    from services.experiment.figures import time_by_target
    from services.experiment.report import entries_markdown, reached_by_entries, time_by_entries

    def run(nav, rep, exploring, times, reached=None):
        return {"navigator": nav, "task": "t", "repeat": rep, "exploration_time_s": exploring, "profile": "default",
                "per_target": [{"time_s": t, "reached": k not in (reached or [])} for k, t in enumerate(times)]}

    # SemaFORR-A misses entries 0 and 1 in one run, entry 2 in the other; SemaFORR misses entry 5 once
    runs = [run("semaforr", 0, 100.0, [10.0] * 6), run("semaforr", 1, 300.0, [20.0] * 6, reached=[5]),
            run("semaforr-a", 0, 0.0, [50.0] * 3 + [10.0] * 3, reached=[0, 1]),
            run("semaforr-a", 1, 0.0, [70.0] * 3 + [20.0] * 3, reached=[2])]
    lines = time_by_target(runs)
    assert lines["semaforr"][0][0] == (0.0, 200.0) and lines["semaforr"][0][-1] == (6.0, 290.0)
    assert lines["semaforr-a"][0][0] == (0.0, 0.0) and lines["semaforr-a"][0][-1] == (6.0, 225.0)
    # groups of five entries: SemaFORR-A pays for what it has not learned yet in the first ones
    assert time_by_entries(runs) == [(0, 4, 210.0, 75.0), (5, 5, 15.0, 15.0)]
    text = "\n".join(entries_markdown(runs))
    assert reached_by_entries(runs) == [(0, 4, 0.7, 1.0), (5, 5, 1.0, 0.5)]
    assert "| 0-4 | 210 | 75 | +135 | 70.0% | 100.0% |" in text and "explored for 200 s" in text
    assert "| 5-5 | 15 | 15 | +0 | 100.0% | 50.0% |" in text


def test_a_setting_varied_runs_both_navigators_at_each_value_and_sets_the_papers_claims_side_by_side(tmp_path):
    out = tmp_path / "bodies"
    argv = [sys.executable, "-m", "services.cli", "experiment", "corridor", "--tasks", "task-1", "--repeats", "1",
            "--explore-minutes", "0.5", "--vary", "robot.body_width_m=0.3,0.5", "--jobs", "2", "--out", str(out)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, env=child_env())
    assert done.returncode == 0, done.stderr
    status = json.loads(done.stdout)
    assert [(s["value"], s["done"]) for s in status["experiments"]] == [("0.3", 2), ("0.5", 2)]
    runs = {w: {nav: json.loads((out / f"robot.body_width_m={w}" / "runs" / f"{nav}--task-1--r0.json").read_text())
                for nav in ("semaforr", "semaforr-a")} for w in ("0.3", "0.5")}
    # each value's runs were made with that body, and scored against that body's true map
    assert runs["0.3"]["semaforr"]["trajectory_sha256"] != runs["0.5"]["semaforr"]["trajectory_sha256"]
    assert all("targets_reachable" in r for by in runs.values() for r in by.values())
    table = (out / "varied.md").read_text()
    row = next(line for line in table.splitlines() if line.startswith("| 0.5 |")).split(" | ")
    s, a = (100 * runs["0.5"][n]["success_rate"] for n in ("semaforr", "semaforr-a"))
    assert float(row[2]) == round(s, 2) and float(row[3]) == round(a, 2) and float(row[4]) == round(s - a, 2)
    csv_rows = (out / "varied.csv").read_text().splitlines()
    assert csv_rows[0].startswith("robot.body_width_m,runs,") and [r.split(",")[0] for r in csv_rows[1:]] == ["0.3", "0.5"]
    assert_drawn_and_rebuilt(out, "varied", table)


def test_a_varied_setting_that_is_malformed_or_refused_stops_before_anything_runs(tmp_path):
    for vary, why in (("robot.body_width_m", "expected KEY=V1,V2"), ("robot.body_width_m=0.2,0.2", "given twice"),
                      ("robot.body_width_m=0.2,-1", "robot.body_width_m"), ("robot.nothing=1", "robot.nothing")):
        done = subprocess.run([sys.executable, "-m", "services.cli", "experiment", "corridor", "--tasks", "task-1",
                               "--vary", vary, "--out", str(tmp_path / "x")],
                              capture_output=True, text=True, timeout=120, env=child_env())
        assert done.returncode == 2 and "--vary" in done.stderr and why in done.stderr, done.stderr
        assert not (tmp_path / "x").exists()
