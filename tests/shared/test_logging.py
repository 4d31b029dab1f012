"""What a Rerun recording carries for a person opening it: a layout, a y-up map, named bars."""

import math

import pytest
from rerun.chunk import RrdReader

from services.arbiter.run import run_task
from shared.config import Config
from shared.logging import Recording, action_name
from worlds import load_world


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    cfg = Config()
    cfg.explorer.minutes = 1.0
    world = load_world("corridor", cfg.robot.radius_m)
    out = tmp_path_factory.mktemp("rrd") / "run.rrd"
    rec = Recording("t", rrd_path=str(out))
    rec.walls(world.segments)
    try:
        run_task(world, cfg, list(world.targets["task-1"])[:2], recording=rec)
    finally:
        rec.close()
    return RrdReader(str(out))


def test_bars_are_named_by_the_action_they_count():
    forward, turn = [0.1, 0.2, 0.4, 0.8, 1.6, 3.2], [math.radians(d) for d in (5, 15, 45, 90)]
    assert action_name("forward", 3, forward, turn) == "forward_0.8m"
    assert action_name("left", 2, forward, turn) == "left_45deg"
    assert action_name("pause", 0, forward, turn) == "pause"


def test_a_recording_that_draws_the_walls_carries_a_layout_with_the_map_at_the_world_extent(recorded):
    blueprints = recorded.blueprints()
    assert len(blueprints) == 1
    paths = recorded.store(store=blueprints[0]).schema().entity_paths()
    assert any(p.endswith("/VisualBounds2D") for p in paths)  # the map's default zoom
    assert sum(p.startswith("/view/") and p.count("/") == 2 for p in paths) == 7  # map, 3 series, 2 logs, votes


def test_travel_logs_time_series_named_vote_bars_and_a_y_up_map(recorded):
    paths = set(recorded.store().schema().entity_paths())
    assert {"/metrics/coverage", "/metrics/decision_ms", "/metrics/distance_m"} <= paths
    assert {"/world", "/model", "/plan"} <= paths  # each root's static y-flip
    bars = {p for p in paths if p.startswith("/arbiter/votes/")}
    assert "/arbiter/votes/forward_3.2m" in bars and "/arbiter/votes/pause" in bars
    assert "/arbiter/votes/action_0" not in bars
