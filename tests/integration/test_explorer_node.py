"""The explorer and the simulator as separate OS processes over Zenoh: the same skeleton as in-process."""

import json
import threading

import pytest

from services.explorer.core import skeleton_message
from services.explorer.run import run_exploration
from services.simulator.client import LocalSim
from services.simulator.core import Simulator
from shared import bus
from shared.config import Config
from shared.messages import SkeletonRequest, SkeletonUpdate, decode, encode
from worlds import load_world

pytestmark = pytest.mark.integration

MINUTES = "4"


def test_exploring_over_zenoh_gives_the_in_process_skeleton(endpoint, start_service, session_to, tmp_path):
    run = "explore-it"
    start_service("simulator", "--world", "small-office", "--run", run, "--listen", endpoint)
    session = session_to(endpoint)
    finals: list[SkeletonUpdate] = []
    versions: list[int] = []
    done = threading.Event()

    def on_update(sample):
        msg = decode(sample.payload.to_bytes(), SkeletonUpdate)
        versions.append(msg.version)
        if msg.final:
            finals.append(msg)
            done.set()

    sub = session.declare_subscriber(bus.Keys(run).explorer_skeleton, on_update)
    summary = tmp_path / "explorer.json"
    explorer = start_service("explorer", "--run", run, "--connect", endpoint, "--minutes", MINUTES,
                             "--json", str(summary))
    assert done.wait(120), explorer.proc.poll()
    # it keeps serving the newest snapshot after exploration
    snap = decode(bus.request(session, bus.Keys(run).explorer_snapshot, encode(SkeletonRequest(run)), 10.0),
                  SkeletonUpdate)
    sub.undeclare()

    cfg = Config()
    cfg.explorer.minutes = float(MINUTES)
    core, last, _ = run_exploration(LocalSim(Simulator(load_world("small-office"), cfg), run), cfg, run)
    local = skeleton_message(run, core.skeleton, last.step, last.sim_time_s, final=True, explorer=core, laser=last)

    remote = finals[-1]
    assert len(remote.regions) > 10 and len(remote.edges) > 5
    assert remote.regions == local.regions and remote.edges == local.edges
    assert all(len(r.ranges) == 4 * 660 for r in remote.regions)  # each region carries its view
    assert remote.version == local.version and remote.step == local.step
    assert snap.regions == local.regions and snap.final
    assert versions == sorted(versions)  # versions only grow
    assert json.loads(summary.read_text())["decisions"] == len(core.points)
