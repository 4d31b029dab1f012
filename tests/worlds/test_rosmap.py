"""ROS map_server maps: tiny PGM images written by tests.helpers.world_files, with the YAML beside them."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from PIL import Image

from tests.helpers.world_files import FREE, OCC, UNKNOWN, write_map
from worlds import load_world
from worlds.model import WorldError
from worlds.rosmap import boundary_segments, load_rosmap

def seg_set(world):
    return {tuple(round(float(v), 6) for v in row) for row in world.segments}


def test_all_free_map_has_its_border_as_four_merged_walls(tmp_path):
    world = load_rosmap(write_map(tmp_path, np.full((8, 10), FREE), resolution=0.5, origin=[1.0, 2.0, 0.0]))
    assert world.bounds == (1.0, 2.0, 6.0, 6.0)
    assert seg_set(world) == {(1, 2, 6, 2), (1, 6, 6, 6), (1, 2, 1, 6), (6, 2, 6, 6)}
    assert world.name == tmp_path.name  # a map.yaml is named after its folder
    assert world.laser is None and world.targets == {}


def test_rows_are_flipped_so_an_obstacle_in_the_top_rows_gives_walls_at_high_y(tmp_path):
    px = np.full((10, 10), FREE)
    px[:2, :] = OCC  # image rows 0 and 1: the top of the map
    world = load_rosmap(write_map(tmp_path, px))
    assert world.bounds == (0.0, 0.0, 10.0, 10.0)
    assert seg_set(world) == {(0, 0, 10, 0), (0, 8, 10, 8), (0, 0, 0, 8), (10, 0, 10, 8)}
    assert world.segments[:, [1, 3]].max() == 8.0


def test_lower_left_pixel_sits_at_the_origin(tmp_path):
    px = np.full((4, 4), OCC)
    px[3, 0] = FREE  # bottom-left pixel of the image
    world = load_rosmap(write_map(tmp_path, px, resolution=0.5, origin=[-3.0, 7.0, 0.0]))
    assert seg_set(world) == {(-3, 7, -2.5, 7), (-3, 7.5, -2.5, 7.5), (-3, 7, -3, 7.5), (-2.5, 7, -2.5, 7.5)}
    assert (world.start.x, world.start.y) == (-2.75, 7.25)


def test_unknown_cells_stop_the_robot_like_occupied_ones(tmp_path):
    px = np.full((8, 8), UNKNOWN)
    px[2:6, 3:7] = FREE  # a 4 x 4 m free room in a sea of grey
    world = load_rosmap(write_map(tmp_path, px))
    # Image rows 2..5 are map rows 2..5 (8 - 6 = 2 up to 8 - 2 = 6).
    assert seg_set(world) == {(3, 2, 7, 2), (3, 6, 7, 6), (3, 2, 3, 6), (7, 2, 7, 6)}


def test_grey_between_the_thresholds_is_unknown_and_light_grey_is_free(tmp_path):
    px = np.full((3, 3), OCC)
    px[1, 0] = 230  # p = 0.098 < 0.196: free
    px[1, 1] = 150  # p = 0.41: unknown
    px[1, 2] = 230
    world = load_rosmap(write_map(tmp_path, px))
    assert seg_set(world) == {(0, 1, 1, 1), (0, 2, 1, 2), (0, 1, 0, 2), (1, 1, 1, 2),
                              (2, 1, 3, 1), (2, 2, 3, 2), (2, 1, 2, 2), (3, 1, 3, 2)}


def test_negate_makes_black_free(tmp_path):
    px = np.full((3, 5), 255)
    px[1, 1:4] = 0
    world = load_rosmap(write_map(tmp_path, px, negate=1))
    assert seg_set(world) == {(1, 1, 4, 1), (1, 2, 4, 2), (1, 1, 1, 2), (4, 1, 4, 2)}


def test_raw_mode_reads_the_pixel_as_the_occupancy_value(tmp_path):
    px = np.full((3, 3), 100)
    px[1, 1] = 0
    px[0, 0] = 255  # unknown
    world = load_rosmap(write_map(tmp_path, px, mode="raw"))
    assert seg_set(world) == {(1, 1, 2, 1), (1, 2, 2, 2), (1, 1, 1, 2), (2, 1, 2, 2)}


def test_collinear_boundary_edges_merge_into_long_walls():
    free = np.ones((200, 300), dtype=bool)
    free[50:80, 100:160] = False  # one block
    seg = boundary_segments(free, 0.05)
    assert len(seg) == 8


def test_chosen_start_is_the_roomiest_cell_of_the_largest_free_region(tmp_path):
    px = np.full((12, 20), OCC)
    px[1:4, 1:4] = FREE     # a 3 x 3 closet
    px[1:11, 6:19] = FREE   # a 13 x 10 hall
    world = load_rosmap(write_map(tmp_path, px))
    assert 6 <= world.start.x <= 19 and 1 <= world.start.y <= 11
    # The hall's middle: 5 cells from its long walls.
    assert world.start.y in (5.5, 6.5)
    assert load_rosmap(write_map(tmp_path, px)).start == world.start  # deterministic


def test_free_yard_outside_an_open_door_is_not_where_the_robot_starts(tmp_path):
    # 0.1 m pixels: a 11 m x 4 m building whose 1 m door opens on a 10 m x 10 m free yard that
    # runs to the map's edge. The yard is roomier, but it is outside.
    px = np.full((100, 220), OCC)
    px[:, 120:] = FREE        # the yard, to the map's border
    px[30:70, 5:115] = FREE   # the building's inside
    px[45:55, 115:120] = FREE  # its door
    world = load_rosmap(write_map(tmp_path, px, resolution=0.1))
    assert 0.5 <= world.start.x <= 11.5 and 3.0 <= world.start.y <= 7.0


def test_closed_building_in_a_free_map_starts_inside(tmp_path):
    px = np.full((100, 220), FREE)  # the whole map free but for the building's walls
    px[28:72, 3:117] = OCC
    px[30:70, 5:115] = FREE
    world = load_rosmap(write_map(tmp_path, px, resolution=0.1))
    assert 0.5 <= world.start.x <= 11.5 and 3.0 <= world.start.y <= 7.0


def test_start_flag_replaces_the_worlds_start_and_keeps_its_heading(tmp_path):
    path = write_map(tmp_path, np.full((8, 10), FREE), start=[2.5, 3.5, 1.25])
    assert load_world(path, 0.4, [6.5, 4.5]).start == load_world(path, 0.4, [6.5, 4.5, 1.25]).start
    s = load_world(path, 0.4, [6.5, 4.5, -0.5]).start
    assert (s.x, s.y, s.theta) == (6.5, 4.5, -0.5)
    with pytest.raises(WorldError, match="start"):
        load_world(path, 0.4, [0.1, 0.1])  # no room for the body against the map's edge


def test_given_start_is_a_semaforr_extension_used_as_is(tmp_path):
    world = load_rosmap(write_map(tmp_path, np.full((8, 10), FREE), start=[2.5, 3.5, 1.25]))
    assert (world.start.x, world.start.y, world.start.theta) == (2.5, 3.5, 1.25)


def test_start_on_an_occupied_cell_is_refused(tmp_path):
    px = np.full((8, 10), FREE)
    px[4, 2] = OCC  # image row 4 is map row 3: y in [3, 4]
    path = write_map(tmp_path, px, start=[2.5, 3.5, 0.0])
    with pytest.raises(WorldError) as err:
        load_rosmap(path)
    assert err.value.path == str(path)
    assert err.value.field == "start"
    assert "no free space at (2.5, 3.5)" in err.value.problem


def test_start_too_close_to_a_wall_is_refused_by_load_world(tmp_path):
    path = write_map(tmp_path, np.full((8, 10), FREE), start=[0.2, 4.0, 0.0])
    with pytest.raises(WorldError) as err:
        load_world(path)
    assert err.value.field == "start"
    assert "no free space at (0.2, 4)" in err.value.problem


def test_load_world_dispatches_a_yaml_with_an_image(tmp_path):
    world = load_world(write_map(tmp_path, np.full((8, 10), FREE), name="lab"))
    assert world.name == "lab"
    assert world.bounds == (0.0, 0.0, 10.0, 8.0)


def test_yaw_rotates_the_map_about_its_origin(tmp_path):
    px = np.full((2, 4), FREE)  # 4 m along x, 2 m along y before the turn
    world = load_rosmap(write_map(tmp_path, px, origin=[1.0, 1.0, math.pi / 2]))
    assert world.bounds == pytest.approx((-1.0, 1.0, 1.0, 5.0))
    assert world.start.theta == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("missing", ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"])
def test_missing_field_is_named(tmp_path, missing):
    path = write_map(tmp_path, np.full((4, 4), FREE), **{missing: None})
    with pytest.raises(WorldError) as err:
        load_rosmap(path)
    assert err.value.path == str(path)
    assert err.value.field == missing
    assert "missing" in err.value.problem


def test_resolution_that_is_not_a_number_is_refused(tmp_path):
    with pytest.raises(WorldError) as err:
        load_rosmap(write_map(tmp_path, np.full((4, 4), FREE), resolution="fine"))
    assert err.value.field == "resolution"
    assert "expected a number, got 'fine'" in err.value.problem


def test_origin_with_two_numbers_is_refused(tmp_path):
    with pytest.raises(WorldError) as err:
        load_rosmap(write_map(tmp_path, np.full((4, 4), FREE), origin=[0, 0]))
    assert err.value.field == "origin"
    assert "x, y, yaw" in err.value.problem


def test_image_that_does_not_exist_names_the_resolved_path(tmp_path):
    path = write_map(tmp_path, np.full((4, 4), FREE))
    doc = yaml.safe_load(path.read_text())
    doc["image"] = "maps/gone.pgm"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(WorldError) as err:
        load_rosmap(path)
    assert err.value.field == "image"
    assert str(tmp_path / "maps" / "gone.pgm") in err.value.problem


def test_file_that_is_not_an_image_is_refused(tmp_path):
    path = write_map(tmp_path, np.full((4, 4), FREE))
    (tmp_path / "map.pgm").write_text("not a picture")
    with pytest.raises(WorldError) as err:
        load_rosmap(path)
    assert err.value.field == "image"
    assert "cannot read" in err.value.problem


@pytest.mark.parametrize("field, value, problem", [
    ("occupied_thresh", 1.5, "must lie in [0, 1], got 1.5"),
    ("free_thresh", -0.1, "must lie in [0, 1], got -0.1"),
    ("free_thresh", 0.7, "must be below occupied_thresh (0.65), got 0.7"),
])
def test_thresholds_out_of_range_or_crossed_are_refused(tmp_path, field, value, problem):
    with pytest.raises(WorldError) as err:
        load_rosmap(write_map(tmp_path, np.full((4, 4), FREE), **{field: value}))
    assert err.value.field == field
    assert problem in err.value.problem


def test_unknown_mode_is_refused(tmp_path):
    with pytest.raises(WorldError) as err:
        load_rosmap(write_map(tmp_path, np.full((4, 4), FREE), mode="binary"))
    assert err.value.field == "mode"
    assert "trinary, scale, raw" in err.value.problem


def test_negate_other_than_zero_or_one_is_refused(tmp_path):
    with pytest.raises(WorldError) as err:
        load_rosmap(write_map(tmp_path, np.full((4, 4), FREE), negate=2))
    assert err.value.field == "negate"


def test_map_with_no_free_cell_is_refused(tmp_path):
    path = write_map(tmp_path, np.full((4, 4), UNKNOWN))
    with pytest.raises(WorldError) as err:
        load_rosmap(path)
    assert err.value.path == str(path)
    assert err.value.field == "image"
    assert "no free cell" in err.value.problem


def test_colour_png_is_read_as_the_mean_of_its_channels(tmp_path):
    rgb = np.zeros((3, 3, 3), dtype=np.uint8)
    rgb[1, 1] = (255, 255, 240)  # mean 250: free
    path = write_map(tmp_path, np.zeros((1, 1)), image_file="colour.png")
    Image.fromarray(rgb).save(tmp_path / "colour.png")
    world = load_rosmap(path)
    assert seg_set(world) == {(1, 1, 2, 1), (1, 2, 2, 2), (1, 1, 1, 2), (2, 1, 2, 2)}


def test_every_command_that_takes_a_world_takes_a_start_and_refuses_a_bad_one(tmp_path, capsys):
    from services.cli import build_parser, main

    assert main(["world", "info", "small-office", "--start", "3,2,1.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["start"] == [3.0, 2.0, 1.5]
    assert main(["world", "info", "small-office", "--start", "3"]) == 2
    assert "sim.start" in capsys.readouterr().err
    # the flag is on the parser every subcommand shares
    args = build_parser().parse_args(["explore", "small-office", "--start", "3,2"])
    assert args.start == "3,2"
