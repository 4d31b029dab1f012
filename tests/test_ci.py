"""CI runs the README's test command: .ci/run reads it from the README rather than keeping a copy."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_test_command_the_readme_gives():
    done = subprocess.run(["bash", ".ci/run", "--print-command"], cwd=ROOT, capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 0, done.stderr
    command = done.stdout.strip()
    assert command in (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert "pip install '.[test]'" in command and command.endswith("pytest")
