"""What a Rerun recording carries for a person opening it: a layout, a y-up map, named bars."""

import math

import numpy as np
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


def _rows(path) -> dict:
    """Every timed row of a recording by entity: its times and components (row ids aside)."""
    out: dict = {}
    for chunk in RrdReader(str(path)).store().stream():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        names = sorted(n for n in batch.schema.names if n != "log_time" and not n.startswith("rerun.controls"))
        columns = {n: batch.column(n).to_pylist() for n in names}
        for k in range(batch.num_rows):
            out.setdefault(chunk.entity_path, []).append(
                tuple((n, repr(columns[n][k])) for n in names if columns[n][k] is not None))
    return {e: sorted(rows) for e, rows in out.items()}


def test_a_recording_sent_in_batches_holds_the_rows_logging_each_would(tmp_path):
    def write(path, batch_views: int) -> None:
        rec = Recording("t", rrd_path=str(path), batch_views=batch_views)
        rng = np.random.default_rng(0)
        for step in range(120):
            rec.set_time(step, 0.5 * step)
            rec.robot(0.1 * step, 2.0, 0.3, 0.4)
            rec.scan(0.1 * step, 2.0, 0.3, rng.uniform(0.0, 5.0, 30), np.linspace(-1.0, 1.0, 30), 4.0)
            rec.event(f"step {step}", level="WARN" if step % 3 else "INFO")
            rec.decision(3, "Greedy", "forward[1]", "won", totals=(1.0, 2.0), votes=[("left_45deg", 1.0),
                                                                                      ("forward_0.4m", 2.0)])
            rec.metric("metrics/decision_ms", 0.1 * step)
        rec.close()

    write(tmp_path / "each.rrd", 1)
    write(tmp_path / "batched.rrd", 50)
    each, batched = _rows(tmp_path / "each.rrd"), _rows(tmp_path / "batched.rrd")
    assert len(each["/world/robot"]) == 120 and len(each["/arbiter/votes/forward_0.4m"]) == 120
    assert batched == each


def test_skeleton_edges_and_stretches_logged_as_arrays_are_the_strips_the_lists_give():
    import rerun as rr

    from shared.logging import _strips

    rng = np.random.default_rng(2)
    edges = [[tuple(map(float, rng.uniform(0, 50, 2))) for _ in range(4)] for _ in range(30)]
    stretches = [(tuple(map(float, rng.uniform(0, 50, 2))), tuple(map(float, rng.uniform(0, 50, 2))))]
    ragged = [[(0.0, 0.0), (1.0, 1.0)], [(2.0, 2.0), (3.0, 3.0), (4.0, 5.0)]]
    for lines, points in [(edges, 4), (stretches, 2), ([], 4), (ragged, 2)]:
        fast = rr.LineStrips2D(_strips(lines, points)).strips.as_arrow_array()
        assert fast.equals(rr.LineStrips2D([list(s) for s in lines]).strips.as_arrow_array())


def test_the_trail_grows_past_its_buffer_and_keeps_every_point_and_the_distance(tmp_path):
    rec = Recording("t", rrd_path=str(tmp_path / "t.rrd"))
    xy = np.cumsum(np.random.default_rng(4).uniform(-0.3, 0.3, (3000, 2)), axis=0)
    for x, y in xy:
        rec.robot(float(x), float(y), 0.0, 0.4)
    assert np.array_equal(rec.trail, xy)
    assert rec.distance_m == pytest.approx(float(np.hypot(*np.diff(xy, axis=0).T).sum()))
    rec.close()
