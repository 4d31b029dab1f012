"""Bad world files give a clear error, never a traceback: the seeded fuzzer over all three
importers, and one regression test for each importer bug it found."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.helpers.world_files import FREE, scene, write_map, write_scene
from worlds import load_world, native
from worlds.fuzz import FORMATS, fuzz_format, fuzz_importers, main, run_one, seed_inputs
from worlds.menge import MAX_BEAMS, load_menge
from worlds.model import MAX_EXTENT_M, WorldError
from worlds.rosmap import MAX_MAP_PIXELS, load_rosmap

REPO = Path(__file__).resolve().parents[2]
TINY_WORLD = """semaforr_world: 1
start: {x: 2.0, y: 2.0}
walls:
  segments: [[0, 0, 8, 0], [8, 0, 8, 6], [8, 6, 0, 6], [0, 6, 0, 0]]
"""


def refused(path, loader=load_world) -> WorldError:
    with pytest.raises(WorldError) as err:
        loader(path)
    assert "\n" not in str(err.value)
    return err.value


def write_world(tmp_path, text: str | bytes = TINY_WORLD, name: str = "world.yaml") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return path


# -- the fuzzer -----------------------------------------------------------------------------------

@pytest.mark.parametrize("fmt", FORMATS)
def test_mutated_world_files_give_only_clear_errors(tmp_path, fmt):
    counts = fuzz_format(fmt, 200, seed=0, workdir=tmp_path)  # `python -m worlds.fuzz --inputs N` for more
    assert counts["other"] == 0, "\n".join(f"{f['mutation']}: {f['exception']}" for f in counts["failures"])
    assert counts["tried"] == 200
    assert counts["loaded"] + counts["clear_error"] == 200
    assert counts["clear_error"] > 70  # most mutants are broken...
    assert counts["loaded"] > 0         # ...and some are still valid worlds


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_seed_the_fuzzer_starts_from_is_a_valid_world(tmp_path, fmt):
    for k, (name, files, main_file) in enumerate(seed_inputs(fmt)):
        assert run_one(tmp_path / str(k), files, main_file) == ("loaded", ""), name


def test_the_fuzzer_is_deterministic_for_a_seed(tmp_path):
    def counts(run: str, seed: int) -> dict:
        return {fmt: {k: v for k, v in c.items() if k != "seconds"}
                for fmt, c in fuzz_importers(25, seed, tmp_path / run).items()}

    first = counts("a", 3)
    assert first == counts("b", 3)
    assert first != counts("c", 4)


def test_fuzz_command_prints_a_table_per_format_and_exits_zero(capsys):
    assert main(["--inputs", "20", "--seed", "1"]) == 0
    out = capsys.readouterr().out
    for fmt in (*FORMATS, "total"):
        assert any(line.split()[:2] == [fmt, "20" if fmt != "total" else str(20 * len(FORMATS))]
                   for line in out.splitlines())
    assert "clear_error" in out and "took" in out


# -- native YAML ----------------------------------------------------------------------------------

def test_a_native_number_too_large_for_a_float_names_the_field(tmp_path):
    err = refused(write_world(tmp_path, TINY_WORLD.replace("[0, 0, 8, 0]", f"[0, 0, {10 ** 400}, 0]")))
    assert err.field == "walls.segments[0][2]"
    assert "expected a finite number" in err.problem and "..." in err.problem  # the 400 digits cut short


def test_a_native_number_past_pythons_digit_limit_is_a_yaml_error(tmp_path):
    err = refused(write_world(tmp_path, TINY_WORLD.replace("x: 2.0", "x: " + "9" * 5000)))
    assert err.field == "<yaml>"


def test_a_native_world_that_is_not_utf8_says_so(tmp_path):
    path = write_world(tmp_path, TINY_WORLD.encode().replace(b"start", b"st\xffrt"))
    err = refused(path)
    assert (err.path, err.field) == (str(path), "<file>")
    assert "not UTF-8 text (byte" in err.problem


# Every YAML loader PyYAML may have been built with: libyaml's (new or old) and pure Python.
LOADERS = [pytest.param(yaml.SafeLoader, id="python")] + (
    [pytest.param(yaml.CSafeLoader, id="libyaml")] if hasattr(yaml, "CSafeLoader") else [])


def nested_value_world(levels: int) -> str:
    """TINY_WORLD with the first segment's x0 a list nested `levels` deep: the file's collections
    then nest levels + 4 deep (document, walls, segments, the segment)."""
    return TINY_WORLD.replace("[0, 0, 8, 0]", f"[{'[' * levels}{']' * levels}, 0, 8, 0]")


@pytest.mark.parametrize("loader", LOADERS)
def test_a_native_value_nested_too_deep_to_print_names_the_field(tmp_path, monkeypatch, loader):
    monkeypatch.setattr(native, "_Loader", loader)
    err = refused(write_world(tmp_path, nested_value_world(native.MAX_NESTING - 4)))
    assert err.field == "walls.segments[0][0]"
    assert err.problem == "expected a number, got [[[[...]]]]"


@pytest.mark.parametrize("levels", [native.MAX_NESTING - 3, 3000])
@pytest.mark.parametrize("loader", LOADERS)
def test_a_native_world_nested_deeper_than_the_limit_is_one_line_with_its_line_and_column(
        tmp_path, monkeypatch, loader, levels):
    monkeypatch.setattr(native, "_Loader", loader)  # libyaml alone would refuse 1000 levels, and Python 300
    err = refused(write_world(tmp_path, nested_value_world(levels)))
    column = len("  segments: [[") + native.MAX_NESTING - 4 + 1
    assert err.field == "<yaml>"
    assert err.problem == (f"not usable YAML at line 4, column {column}: "
                           f"collections nested more than {native.MAX_NESTING} deep")


def test_an_area_name_that_is_a_list_names_the_field(tmp_path):
    text = TINY_WORLD + "areas:\n  - {kind: room, rect: [0, 0, 8, 6], name: [a, [b]]}\n"
    err = refused(write_world(tmp_path, text))
    assert err.field == "areas[0].name"
    assert "expected a string" in err.problem


def test_a_yaml_syntax_error_is_one_line_with_its_line_and_column(tmp_path):
    err = refused(write_world(tmp_path, TINY_WORLD.replace("[8, 0, 8, 6]", "[8, 0, 8, 6")))
    assert err.field == "<yaml>"
    assert err.problem.startswith("not valid YAML at line 5, column ")


def test_a_yaml_control_character_is_one_line_with_its_position(tmp_path):
    err = refused(write_world(tmp_path, TINY_WORLD.replace("2.0}", "2.0\x01}")))
    assert err.field == "<yaml>"
    assert "#x0001 is not allowed" in err.problem


@pytest.mark.parametrize("text, field", [
    (TINY_WORLD.replace("[8, 6, 0, 6]", "[8, 6, 0, 1.0e+9]"), "walls"),
    (TINY_WORLD + "bounds: [0, 0, 5000, 6]\n", "bounds"),
], ids=["walls", "bounds"])
def test_a_native_world_larger_than_the_limit_names_the_field(tmp_path, text, field):
    err = refused(write_world(tmp_path, text))
    assert err.field == field
    assert f"at most {MAX_EXTENT_M:g} m a side" in err.problem


# -- Menge XML ------------------------------------------------------------------------------------

def test_a_menge_scene_declaring_an_unknown_encoding_is_refused(tmp_path):
    path = write_scene(tmp_path, scene().replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="UTF-9"?>'))
    err = refused(path, load_menge)
    assert (err.path, err.field) == (str(path), "<xml>")
    assert "unknown encoding" in err.problem


def test_a_menge_wall_beyond_the_limit_names_the_obstacle_set(tmp_path):
    err = refused(write_scene(tmp_path, scene().replace('p_x="10" p_y="8"', 'p_x="10" p_y="1e5"')), load_menge)
    assert err.field == "ObstacleSet"
    assert "the world would be 10 m x 100000 m" in err.problem


@pytest.mark.parametrize("start, end, increment", [("-1e308", "1e308", "0.005"), ("-1.9", "1.9", "1e-9")])
def test_a_menge_laser_with_too_many_beams_names_the_increment(tmp_path, start, end, increment):
    profiles = (f'<AgentProfile name="group1"><Common start_angle="{start}" end_angle="{end}" '
                f'increment="{increment}" range_max="25"/></AgentProfile>')
    err = refused(write_scene(tmp_path, scene(profiles=profiles)), load_menge)
    assert err.field == "AgentProfile[0]/Common@increment"
    assert f"at most {MAX_BEAMS:,}" in err.problem


# -- ROS maps -------------------------------------------------------------------------------------

@pytest.mark.parametrize("resolution", [0, 0.0, -0.05])
def test_a_ros_map_with_zero_or_negative_resolution_names_the_field(tmp_path, resolution):
    err = refused(write_map(tmp_path, np.full((4, 4), FREE), resolution=resolution), load_rosmap)
    assert err.field == "resolution"
    assert "must be positive" in err.problem


def test_a_ros_map_with_a_resolution_past_the_float_range_names_the_field(tmp_path):
    err = refused(write_map(tmp_path, np.full((4, 4), FREE), resolution=1e308), load_rosmap)
    assert err.field == "resolution"
    assert "not finite" in err.problem


def test_a_ros_map_too_large_for_the_limit_names_the_resolution(tmp_path):
    err = refused(write_map(tmp_path, np.full((4, 4), FREE), resolution=300.0), load_rosmap)
    assert err.field == "resolution"
    assert "1200 m x 1200 m" in err.problem


def test_a_ros_map_moved_where_floats_lose_its_cells_names_the_origin(tmp_path):
    # At 1.7e308 a 4 m map has zero width in floats: it used to load with empty bounds.
    err = refused(write_map(tmp_path, np.full((4, 4), FREE), origin=[1.7e308, 0.0, 0.0]), load_rosmap)
    assert err.field == "origin"
    assert "beyond 1e+09 m from the origin" in err.problem


def test_a_ros_map_at_utm_coordinates_still_loads(tmp_path):
    world = load_rosmap(write_map(tmp_path, np.full((4, 4), FREE), origin=[500000.0, 4649776.0, 0.0]))
    assert world.bounds == (500000.0, 4649776.0, 500004.0, 4649780.0)


def test_a_ros_map_start_beyond_the_float_range_is_off_the_map(tmp_path):
    err = refused(write_map(tmp_path, np.full((8, 10), FREE), resolution=0.05, start=[1e308, 1.0, 0.0]),
                  load_rosmap)
    assert err.field == "start"
    assert "off the map" in err.problem


def test_a_ros_map_image_whose_header_claims_a_huge_size_is_refused_before_decoding(tmp_path):
    path = write_map(tmp_path, np.full((4, 4), FREE))
    (tmp_path / "map.pgm").write_bytes(b"P5\n9000 9000\n255\n" + bytes(16))
    err = refused(path, load_rosmap)
    assert err.field == "image"
    assert f"9000 x 9000 pixels; 1 to {MAX_MAP_PIXELS:,} pixels are read" in err.problem


def test_a_ros_map_image_claiming_billions_of_pixels_is_refused(tmp_path):
    path = write_map(tmp_path, np.full((4, 4), FREE))
    (tmp_path / "map.pgm").write_bytes(b"P5\n1000000000 1000000000\n255\n" + bytes(16))
    err = refused(path, load_rosmap)
    assert err.field == "image"
    assert "cannot read" in err.problem and "DecompressionBombError" in err.problem


@pytest.mark.parametrize("header", [b"P5\n4 4\n65536\n", b"P5\n4 4\n0\n", b"P5\n4 \x11\n255\n"])
def test_a_ros_map_image_with_a_broken_pgm_header_names_the_image(tmp_path, header):
    path = write_map(tmp_path, np.full((4, 4), FREE))
    (tmp_path / "map.pgm").write_bytes(header + bytes([FREE]) * 16)
    err = refused(path, load_rosmap)
    assert (err.path, err.field) == (str(path), "image")
    assert "cannot read" in err.problem


def test_a_ros_map_image_name_too_long_for_the_file_system_names_the_image(tmp_path):
    path = write_map(tmp_path, np.full((4, 4), FREE))
    doc = yaml.safe_load(path.read_text())
    doc["image"] = "x" * 5000 + ".pgm"
    path.write_text(yaml.safe_dump(doc))
    err = refused(path, load_rosmap)
    assert err.field == "image"
    assert "x..." in err.problem  # the name is quoted cut short


def test_a_ros_map_yaml_that_is_not_utf8_says_so(tmp_path):
    path = write_map(tmp_path, np.full((4, 4), FREE))
    path.write_bytes(path.read_bytes().replace(b"negate", b"neg\xe9te"))
    err = refused(path, load_rosmap)
    assert (err.path, err.field) == (str(path), "<file>")
    assert "not UTF-8" in err.problem


def test_valid_ros_map_still_loads_with_its_start(tmp_path):
    world = load_rosmap(write_map(tmp_path, np.full((8, 10), FREE), start=[2.5, 3.5, 1.25]))
    assert (world.start.x, world.start.y, world.start.theta) == (2.5, 3.5, 1.25)
    assert all(math.isfinite(v) for v in world.bounds)


# -- the command line -----------------------------------------------------------------------------

def _broken_native(tmp_path: Path) -> Path:
    return write_world(tmp_path, TINY_WORLD[:60])


def _broken_menge(tmp_path: Path) -> Path:
    return write_scene(tmp_path, scene().replace('p_x="5" p_y="3"', 'p_x="5" p_y="inf"'))


def _broken_rosmap(tmp_path: Path) -> Path:
    path = write_map(tmp_path, np.full((4, 4), FREE))
    (tmp_path / "map.pgm").write_bytes(b"P5\n4 4\n65536\n" + bytes(16))
    return path


@pytest.mark.parametrize("broken", [_broken_native, _broken_menge, _broken_rosmap])
def test_world_info_on_a_broken_file_prints_one_line_and_exits_non_zero(tmp_path, broken):
    path = broken(tmp_path)
    run = subprocess.run([sys.executable, "-m", "services.cli", "world", "info", str(path)], cwd=REPO,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode != 0
    assert "Traceback" not in run.stderr
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("semaforr: error: ")
    assert path.name in lines[0]
    assert run.stdout == ""
