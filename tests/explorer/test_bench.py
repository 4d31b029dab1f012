"""`semaforr bench explore`: which labels score which floor."""

from __future__ import annotations

from services.explorer.bench import bench_explore, explore_once
from worlds import load_world
from worlds.generator import generate_office
from worlds.native import load_areas

from tests.helpers.explorer import config


def test_a_truth_file_for_the_named_floor_scores_it_and_leaves_each_generated_floor_to_its_own_labels(tmp_path):
    truth = tmp_path / "corridor-hallways.yaml"
    truth.write_text("areas:\n  - {kind: hallway, name: main, rect: [0.3, 0.3, 29.7, 2.7]}\n")
    cfg = config(minutes=1.0)
    out = bench_explore(["corridor"], cfg, [0], truth=str(truth), generate=[100], progress=lambda _: None)
    named, generated = out["runs"]
    assert named["world"] == "corridor" and generated["world"] == "generated-100"
    assert named["hallway_coverage"] == explore_once(load_world("corridor"), cfg, 0, load_areas(truth))["hallway_coverage"]
    floor = generate_office(100, name="generated-100")
    own = explore_once(floor, cfg, 0)["hallway_coverage"]
    foreign = explore_once(floor, cfg, 0, load_areas(truth))["hallway_coverage"]
    assert own != foreign  # the corridor's rectangle is not this floor's hallways
    assert generated["hallway_coverage"] == own
