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

from services.cli import child_env, free_port, spawn_service, stop_service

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


def test_compose_services_run_as_local_processes_against_a_python_router(tmp_path):
    spec = yaml.safe_load(COMPOSE.read_text())
    services = spec["services"]
    assert services["zenoh"]["image"].startswith("eclipse/zenoh")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = spawn_service(["router", "--listen", endpoint])
    started = [router]

    def start(name: str, **overrides) -> subprocess.Popen:
        env = _service_env(services[name], endpoint, tmp_path)
        env.update(overrides)
        command = [c.replace("/data", str(tmp_path)) for c in services[name]["command"]]
        proc = subprocess.Popen([sys.executable, "-m", "services.cli", *command], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        started.append(proc)
        return proc

    targets = tmp_path / "two.conf"
    targets.write_text("6.21 3.1\n16.426 6.002\n")
    try:
        start("simulator", SEMAFORR_WORLD="small-office")  # the default floor works too; a small one is quick
        start("planner")
        start("advisors", SEMAFORR_WORLD="small-office")
        arbiter = start("arbiter", SEMAFORR_WORLD="small-office", SEMAFORR_TARGETS=str(targets))
        explorer = start("explorer", SEMAFORR_MINUTES="2")
        out, _ = explorer.communicate(timeout=120)
        assert explorer.returncode == 0, out
        summary = json.loads((tmp_path / "explorer.json").read_text())
        assert summary["decisions"] > 20 and summary["skeleton"]["vertices"] > 0
        out, _ = arbiter.communicate(timeout=180)
        assert arbiter.returncode == 0, out
        result = json.loads((tmp_path / "result.json").read_text())
        assert result["targets_total"] == 2 and result["decisions_without_advice"] == 0
        assert result["targets_reached"] >= 1
    finally:
        outputs = [stop_service(p) for p in reversed(started)]
    assert all(p.returncode == 0 for p in started), outputs
    for name in ("explorer", "simulator", "arbiter"):
        assert (tmp_path / f"{name}.rrd").stat().st_size > 0, name
