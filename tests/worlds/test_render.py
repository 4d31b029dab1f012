"""Pictures and summaries of worlds built by hand."""

from __future__ import annotations


import numpy as np
import pytest
from PIL import Image

from worlds.model import Area, StartPose, World
from worlds.render import MARGIN_PX, render_png, world_info


def box_room(width: float = 10.0, height: float = 8.0, inner=()) -> World:
    """A closed rectangular room, with optional extra wall segments inside."""
    ring = [[0, 0, width, 0], [width, 0, width, height], [width, height, 0, height], [0, height, 0, 0]]
    seg = np.array(ring + [list(s) for s in inner], dtype=np.float64)
    return World(name="box", segments=seg, start=StartPose(2.0, 2.0, 0.5), bounds=(0.0, 0.0, width, height),
                 targets={"task-1": [(8.0, 6.0), (5.0, 4.0)], "task-2": [(1.0, 7.0)]},
                 areas=(Area("hallway", (0.0, 0.0, 10.0, 2.0), "south"), Area("room", (0.0, 2.0, 10.0, 8.0)),
                        Area("doorway", (4.0, 1.8, 5.0, 2.2))),
                 source="hand-built")


def test_render_at_a_given_scale_has_the_expected_size(tmp_path):
    out = tmp_path / "box.png"
    size = render_png(box_room(), out, px_per_m=20)
    with Image.open(out) as im:
        assert im.format == "PNG"
        assert im.size == size == (10 * 20 + 2 * MARGIN_PX, 8 * 20 + 2 * MARGIN_PX)


def test_render_without_a_scale_fits_the_longer_side_to_max_px(tmp_path):
    out = tmp_path / "wide.png"
    world = box_room(width=136.0, height=96.0)
    render_png(world, out, max_px=800)
    with Image.open(out) as im:
        assert im.size[0] == 800
        assert im.size[1] < 800


def test_walls_are_dark_and_y_grows_up(tmp_path):
    # A wall across the upper part of the room only: it must show in the image's upper half.
    world = box_room(inner=[(1.0, 6.5, 9.0, 6.5)])
    world = World(world.name, world.segments, world.start, world.bounds, source="x")  # no fills, no targets
    out = tmp_path / "up.png"
    render_png(world, out, px_per_m=20)
    with Image.open(out) as im:
        grey = np.asarray(im.convert("L"))
    row_up = MARGIN_PX + int((8.0 - 6.5) * 20)     # y = 6.5 m, counted from the top
    row_down = MARGIN_PX + int((8.0 - 1.5) * 20)   # y = 1.5 m, where a flipped picture would put it
    col = MARGIN_PX + 6 * 20
    assert grey[row_up - 1:row_up + 2, col].min() < 80
    assert grey[row_down - 1:row_down + 2, col].min() > 200


def test_truth_areas_start_and_targets_are_drawn_in_colour(tmp_path):
    out = tmp_path / "colour.png"
    render_png(box_room(), out, px_per_m=20, extra={"path": [(2.0, 2.0), (8.0, 6.0)]})
    with Image.open(out) as im:
        rgb = np.asarray(im.convert("RGB")).astype(int)
    # Inside the hallway fill (y = 1 m), away from anything drawn: light blue.
    r, g, b = rgb[MARGIN_PX + 7 * 20, MARGIN_PX + 9 * 20]
    assert b > r and b > 230
    # The start circle's rim (0.4 m = 8 px left of (2, 2)) is red.
    r, g, b = rgb[MARGIN_PX + 6 * 20, MARGIN_PX + 2 * 20 - 8]
    assert r > 150 and g < 100 and b < 100


def test_world_info_summarises_the_world():
    info = world_info(box_room())
    assert info["name"] == "box"
    assert (info["width_m"], info["height_m"]) == (10.0, 8.0)
    assert info["segments"] == 4
    assert info["start"] == [2.0, 2.0, 0.5]
    assert info["targets"] == {"task-1": 2, "task-2": 1}
    assert info["source"] == "hand-built"
    # The room's floor on a 0.1 m grid, less the wall cells' rim.
    assert 72.0 < info["free_area_m2"] <= 80.0


def test_free_area_counts_only_the_floor_reachable_from_the_start():
    walled_off = box_room(inner=[(5.0, 0.0, 5.0, 8.0)])  # start at x = 2 sees the west half
    assert world_info(walled_off)["free_area_m2"] == pytest.approx(world_info(box_room())["free_area_m2"] / 2, rel=0.05)


def test_world_info_on_a_gcworld_sized_floor_counts_its_free_area():
    # how fast is a benchmark's business, not a timed assertion's (one failed under load)
    rng = np.random.default_rng(3)
    a = rng.uniform([0, 0], [110, 70], size=(9000, 2))
    pieces = np.column_stack([a, a + rng.uniform(-0.5, 0.5, size=(9000, 2))])
    world = box_room(width=110.0, height=70.0, inner=pieces)
    info = world_info(world)
    assert 0.0 < info["free_area_m2"] < 110.0 * 70.0
