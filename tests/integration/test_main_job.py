"""The README's main job, run as a user runs it, and its recording read back."""

import json
import subprocess
import sys

import pytest
from rerun.chunk import RrdReader

from services.launch import child_env

pytestmark = pytest.mark.integration


def test_main_job_runs_five_services_and_writes_one_recording_with_plans_and_any_votes(tmp_path):
    rrd, bag, result = tmp_path / "up.rrd", tmp_path / "up-ros2.mcap", tmp_path / "up.json"
    targets = tmp_path / "two.conf"
    targets.write_text("6.21 3.1\n16.426 6.002\n")
    done = subprocess.run([sys.executable, "-m", "services.cli", "up", "--world", "small-office", "--minutes", "3",
                           "--targets", str(targets), "--rrd", str(rrd), "--json", str(result),
                           "--ros2-bag", str(bag)],
                          capture_output=True, text=True, timeout=240, cwd=tmp_path, env=child_env())
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) <= 20, done.stdout  # a person's summary, not the JSON: it fits on one screen
    assert "reached      2 of 2 targets" in done.stdout or "reached      1 of 2 targets" in done.stdout
    assert f"rerun {rrd}" in done.stdout and str(bag) in done.stdout
    # the run as a picture, by default beside where it ran (services.arbiter.figure)
    assert "semaforr-up.png" in done.stdout and (tmp_path / "semaforr-up.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads(result.read_text())
    assert summary["transport"] == "zenoh" and summary["targets_total"] == 2
    assert summary["targets_reached"] >= 1 and summary["skeleton"]["vertices"] > 5
    assert summary["decisions_without_advice"] == 0
    _every_topic_of_the_ros2_bag_decodes_with_foxglove_decoder(bag)
    store = RrdReader(str(rrd)).store()  # refuses a file without a footer: every node closed cleanly
    schema = store.schema()
    paths = set(schema.entity_paths())
    timelines = {str(c) for c in schema.index_columns()}
    assert any("step" in t for t in timelines) and any("sim_time" in t for t in timelines)
    assert {"/world/walls", "/world/robot", "/world/robot/scan", "/world/robot/trail", "/model/regions",
            "/model/passages", "/plan/waypoints", "/plan/target", "/arbiter/events", "/metrics/coverage",
            "/metrics/decision_ms", "/metrics/distance_m", "/model/ended"} <= paths
    bars = {p for p in paths if p.startswith("/arbiter/votes/")}
    if summary["decisions_by_tier"].get("3", 0):  # one bar per action, by name, once the vote has decided
        assert {"/arbiter/votes/forward_0.8m", "/arbiter/votes/left_45deg"} <= bars
    else:  # tier 1 decided every time (FindAWay chooses among the moves left standing): no vote to show
        assert not bars and summary["decisions_by_tier"]["1"] > 0


def _every_topic_of_the_ros2_bag_decodes_with_foxglove_decoder(bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from services.recorder.ros2 import TOPICS

    seen: dict[str, int] = {}
    with open(bag, "rb") as f:
        for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic == "/scan":
                assert len(msg.ranges) == 660
            elif channel.topic == "/map":
                assert msg.info.resolution == pytest.approx(0.1) and len(msg.data) == msg.info.width * msg.info.height
    assert set(seen) == set(TOPICS)
    assert seen["/scan"] == seen["/tf"] == seen["/odom"] and seen["/plan"] >= 2
