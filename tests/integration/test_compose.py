"""docker-compose.yml: valid for docker-compose, and its service commands work as local processes.

There is no Docker engine here, so the file is checked two ways: Debian's `docker-compose config`
validates it, and each service's own `command` and `environment` are started as local processes
with the Python router standing in for the eclipse/zenoh image.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from services.launch import child_env, free_port, spawn, stop

ROOT = Path(__file__).resolve().parents[2]
COMPOSE = ROOT / "docker-compose.yml"

pytestmark = pytest.mark.integration


def test_compose_file_is_valid_for_docker_compose():
    exe = shutil.which("docker-compose")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("docker-compose is not installed; .ci/run installs Debian's docker-compose package")
        pytest.skip("Debian's docker-compose is not installed here (.ci/run installs it in CI)")
    done = subprocess.run([exe, "-f", str(COMPOSE), "config", "-q"], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr


def _service_env(service: dict, endpoint: str, data: Path) -> dict:
    env = child_env()
    for key, value in (service.get("environment") or {}).items():
        value = str(value)
        if key.startswith("SEMAFORR_") and "${" in value:  # compose interpolation: take the default
            value = value.split(":-", 1)[1].rstrip("}")
        env[key] = value.replace("/data", str(data))
    env["SEMAFORR_CONNECT"] = endpoint
    return env


def _start_order(services: dict) -> list[str]:
    """The services in an order that respects `depends_on` (as compose starts them)."""
    order: list[str] = []

    def visit(name: str) -> None:
        if name not in order:
            for dep in services[name].get("depends_on") or []:
                visit(dep)
            order.append(name)

    for name in services:
        visit(name)
    return [n for n in order if n != "zenoh"]


def test_compose_up_runs_exploration_and_a_task_and_every_service_exits_cleanly(tmp_path):
    """`docker compose up` as local processes: every service's own command and environment,
    started in dependency order against a Python router; each must end by itself, exit 0, and
    leave its files on the volume (here tmp_path)."""
    spec = yaml.safe_load(COMPOSE.read_text())
    services = spec["services"]
    assert services["zenoh"]["image"].startswith("eclipse/zenoh")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = spawn(["router", "--listen", endpoint])
    targets = tmp_path / "two.conf"
    targets.write_text("6.21 3.1\n16.426 6.002\n")
    small = {"SEMAFORR_WORLD": "small-office", "SEMAFORR_TARGETS": str(targets), "SEMAFORR_MINUTES": "2"}
    started: dict[str, subprocess.Popen] = {}
    try:
        for name in _start_order(services):
            env = _service_env(services[name], endpoint, tmp_path)
            env.update({k: v for k, v in small.items() if k in env})
            command = [c.replace("/data", str(tmp_path)) for c in services[name]["command"]]
            log = open(tmp_path / f"{name}.log", "w")  # a file: a pipe nobody reads would block the service
            started[name] = subprocess.Popen([sys.executable, "-m", "services.cli", *command], env=env,
                                             stdout=log, stderr=subprocess.STDOUT, text=True)
        for proc in started.values():
            proc.wait(timeout=240)
        outputs = {name: (tmp_path / f"{name}.log").read_text()[-3000:] for name in started}
    finally:
        for proc in started.values():
            if proc.poll() is None:
                proc.kill()
        stop(router)
    assert {n: p.returncode for n, p in started.items()} == {n: 0 for n in started}, outputs
    summary = json.loads((tmp_path / "explorer.json").read_text())
    assert summary["decisions"] > 20 and summary["skeleton"]["vertices"] > 0
    result = json.loads((tmp_path / "result.json").read_text())
    assert (tmp_path / "result.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"  # the arbiter drew the run
    assert result["targets_total"] == 2 and result["decisions_without_advice"] == 0
    assert result["targets_reached"] >= 1 and result["faults"] == []
    for name in ("explorer", "simulator", "arbiter"):
        assert (tmp_path / f"{name}.rrd").stat().st_size > 0, name
    from shared.bag import bag_info

    info = bag_info(tmp_path / "run.mcap")
    assert info["per_key"].get("semaforr/compose/arbiter/result") == 1
    assert info["per_key"]["semaforr/compose/sim/view"] > 20
