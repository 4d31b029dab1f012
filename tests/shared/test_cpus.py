"""Where the services of a run may run (`shared.cpus`): the lock-step chain on one CPU, the
advisors on another."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from shared import cpus

ROOT = Path(__file__).resolve().parents[2]
RUN = ["simulator", "planner", "advisors", "arbiter", "explorer"]


def test_on_two_cpus_the_chain_shares_the_first_and_the_advisors_take_the_second():
    assert cpus.placement(RUN, [0, 1]) == {"simulator": "0", "arbiter": "0", "explorer": "0", "advisors": "1"}


def test_the_planner_and_the_recorder_may_run_anywhere():
    placed = cpus.placement([*RUN, "recorder"], [2, 3, 5])
    assert "planner" not in placed and "recorder" not in placed
    assert placed["simulator"] == "2" and placed["advisors"] == "3"


def test_a_machine_of_one_cpu_or_placement_off_places_nobody():
    assert cpus.placement(RUN, [0]) == {}
    assert cpus.placement(RUN, []) == {}
    assert cpus.placement(RUN, [0, 1], "off") == {}


def test_an_unknown_placement_mode_is_refused_by_name():
    with pytest.raises(cpus.PlacementError, match="'spread'"):
        cpus.placement(RUN, [0, 1], "spread")


def test_cpu_lists_read_like_taskset_lists():
    assert cpus.parse("0") == [0]
    assert cpus.parse("1,3") == [1, 3]
    assert cpus.parse("0-2,5, 1") == [0, 1, 2, 5]


@pytest.mark.parametrize("text, problem", [("", "no CPU"), ("a", "'a' is not a CPU number"),
                                           ("3-1", "'3-1' is not a CPU range"), ("-1", "not a CPU")])
def test_a_bad_cpu_list_is_refused_with_what_is_wrong(text, problem):
    with pytest.raises(cpus.PlacementError, match=problem):
        cpus.parse(text)


def test_no_cpu_list_in_the_environment_leaves_the_process_where_it_is():
    assert cpus.apply({}) is None


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="CPU affinity is Linux's")
def test_a_service_process_started_with_a_cpu_list_keeps_every_later_thread_on_it():
    # in a child: a process's affinity is its own for good once set
    first = cpus.available()[0]
    code = textwrap.dedent(f"""
        import os, threading
        from shared import cpus
        print(cpus.apply({{"SEMAFORR_CPUS": "{first},99999"}}))  # a CPU this machine lacks is left out
        seen = []
        t = threading.Thread(target=lambda: seen.append(sorted(os.sched_getaffinity(0))))
        t.start(); t.join()
        print(seen[0])
    """)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == [f"[{first}]", f"[{first}]"]


def test_the_command_line_refuses_a_bad_cpu_list_before_it_does_anything():
    env = {**os.environ, "SEMAFORR_CPUS": "two"}
    out = subprocess.run([sys.executable, "-m", "services.cli", "config"], cwd=ROOT, env=env, capture_output=True,
                         text=True)
    assert out.returncode == 2
    assert "SEMAFORR_CPUS='two'" in out.stderr
