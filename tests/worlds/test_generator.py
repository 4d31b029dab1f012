"""The office-floor generator and the built-in worlds it makes (paper, sections I and V)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from worlds import BUILTIN_DIR, load_world
from worlds.generator import (TRUTH_DOORWAY, TRUTH_HALLWAY, TRUTH_NONE, TRUTH_ROOM, clearance_many,
                              generate_corridor, generate_office, generate_t_junction, main, truth_grid)
from worlds.model import Area, StartPose, World
from worlds.native import load_native, save_native
from worlds.raster import reachable_free

BODY_RADIUS = 0.4   # Freight's 0.8 m body
LASER_RANGE = 25.0  # V: 25 m
WALL = 0.12         # interior double-wall thickness: hallway rectangles run wall centre to centre


@pytest.fixture(scope="module")
def default():
    return load_world("office-default")


@pytest.fixture(scope="module")
def small():
    return load_world("small-office")


def _long_side(rect):
    return max(rect[2] - rect[0], rect[3] - rect[1])


def _short_side(rect):
    return min(rect[2] - rect[0], rect[3] - rect[1])


def _rooms(world: World) -> dict[str, list[tuple]]:
    out: dict[str, list[tuple]] = {}
    for a in world.areas:
        if a.kind == "room":
            out.setdefault(a.name, []).append(a.rect)
    return out


def _kind_at(world: World, x: float, y: float) -> set[str]:
    return {a.kind for a in world.areas if a.contains(np.array(x), np.array(y))}


def _body_reach(world: World, res: float = 0.05):
    """An independent check of the generator's own: flood fill on a 5 cm grid, keeping cells
    whose distance to the nearest wall cell leaves room for the body's radius."""
    free, origin = reachable_free(world, res)
    room = ndimage.distance_transform_edt(free) * res
    labels, _ = ndimage.label(free & (room >= BODY_RADIUS - res))
    i = int((world.start.x - origin[0]) / res)
    j = int((world.start.y - origin[1]) / res)
    assert labels[j, i] > 0, "the start itself has no room for the body"
    return labels == labels[j, i], free, origin


def _reached_near(mask, origin, res, x, y, radius):
    r = int(math.ceil(radius / res))
    i, j = int((x - origin[0]) / res), int((y - origin[1]) / res)
    return bool(mask[max(0, j - r):j + r + 1, max(0, i - r):i + r + 1].any())


def test_same_seed_gives_same_floor():
    a = generate_office(5, 30, 20)
    b = generate_office(5, 30, 20)
    c = generate_office(6, 30, 20)
    assert np.array_equal(a.segments, b.segments)
    assert a.areas == b.areas and a.targets == b.targets and a.start == b.start
    assert not (a.segments.shape == c.segments.shape and np.array_equal(a.segments, c.segments))


@pytest.mark.parametrize("name, make", [
    ("office-default", lambda: generate_office(1, name="office-default")),
    ("small-office", lambda: generate_office(1, 30, 20, name="small-office")),
    ("corridor", lambda: generate_corridor(0)),
    ("t-junction", lambda: generate_t_junction(0)),
])
def test_builtin_world_regenerates_bit_for_bit_from_its_readme_command(tmp_path, name, make):
    out = tmp_path / f"{name}.yaml"
    save_native(make(), out)
    assert out.read_bytes() == (BUILTIN_DIR / f"{name}.yaml").read_bytes()


@pytest.mark.parametrize("name", ["office-default", "small-office", "corridor", "t-junction"])
def test_builtin_worlds_load_by_name(name):
    world = load_world(name, body_radius=BODY_RADIUS)  # also checks the start has room for the body
    assert world.name == name
    assert world.targets and all(len(v) >= 4 for v in world.targets.values())
    assert any(a.kind == "hallway" for a in world.areas)
    assert "hallway" in _kind_at(world, world.start.x, world.start.y)


def test_builtin_world_sizes_are_as_documented(default, small):
    corridor, tee = load_world("corridor"), load_world("t-junction")
    assert (default.width_m, default.height_m) == (110.0, 70.0)
    assert len(default.segments) >= 8000  # GCWorld has 8,892
    assert (BUILTIN_DIR / "office-default.yaml").stat().st_size < 1_000_000
    assert (small.width_m, small.height_m) == (30.0, 20.0) and len(small.segments) < 1500
    assert len(corridor.segments) < 100 and 28 <= corridor.width_m <= 32
    assert len(tee.segments) < 30


def test_default_floor_walls_are_short_irregular_pieces_not_duplicates(default):
    seg = default.segments
    length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
    assert np.mean(length <= 1.5 + 1e-6) > 0.97
    assert 0.3 <= np.median(length) <= 1.0
    # Jitter: most pieces of the walls are a millimetre or two off the axes.
    axis_aligned = (seg[:, 0] == seg[:, 2]) | (seg[:, 1] == seg[:, 3])
    assert axis_aligned.mean() < 0.8
    canon = np.where((seg[:, :1] < seg[:, 2:3]) | ((seg[:, :1] == seg[:, 2:3]) & (seg[:, 1:2] <= seg[:, 3:4])),
                     seg, seg[:, [2, 3, 0, 1]])
    assert len(np.unique(canon, axis=0)) == len(seg)


def test_default_floor_has_hallways_longer_than_the_laser(default):
    halls = [a.rect for a in default.areas if a.kind == "hallway"]
    long_ones = {a.name for a in default.areas if a.kind == "hallway" and _long_side(a.rect) > LASER_RANGE}
    assert len(long_ones) >= 4
    for rect in halls:
        if _long_side(rect) >= 4.0:  # not an alcove
            clear = _short_side(rect) - WALL
            assert 1.8 - 0.01 <= clear <= 3.0 + 0.01, rect


def test_hallway_jogs_step_sideways_by_a_little(default):
    steps = []
    by_name: dict[str, list[tuple]] = {}
    for a in default.areas:
        if a.kind == "hallway" and _long_side(a.rect) >= 3.0:
            by_name.setdefault(a.name, []).append(a.rect)
    for rects in by_name.values():
        for p, q in zip(rects, rects[1:]):
            horizontal = p[2] - p[0] > p[3] - p[1]
            if horizontal and abs(p[2] - q[0]) < 1e-3:
                steps.append(abs((p[1] + p[3]) / 2 - (q[1] + q[3]) / 2))
            elif not horizontal and abs(p[3] - q[1]) < 1e-3:
                steps.append(abs((p[0] + p[2]) / 2 - (q[0] + q[2]) / 2))
    assert len(steps) >= 3
    assert all(0.3 - 1e-3 <= s <= 1.0 + 1e-3 for s in steps), steps


def test_doorways_are_a_little_wider_than_the_robot(default, small):
    for world in (default, small, load_world("corridor")):
        doors = [a for a in world.areas if a.kind == "doorway"]
        assert doors
        for d in doors:
            width, depth = _long_side(d.rect), _short_side(d.rect)
            assert 0.85 - 0.002 <= width <= 1.2 + 0.002, d
            assert depth == pytest.approx(0.3, abs=0.002)
            x, y = (d.rect[0] + d.rect[2]) / 2, (d.rect[1] + d.rect[3]) / 2
            # The opening is really open: its middle is half its width from the jambs.
            assert clearance_many(world.segments, [(x, y)])[0] >= width / 2 - 0.005, d


def test_every_room_is_reachable_for_the_body(default, small):
    for world in (small, default):
        reach, _, origin = _body_reach(world)
        for name, rects in _rooms(world).items():
            best = max(rects, key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
            cx, cy = (best[0] + best[2]) / 2, (best[1] + best[3]) / 2
            assert _reached_near(reach, origin, 0.05, cx, cy, 1.0), f"{world.name}: {name} at ({cx:.1f}, {cy:.1f})"
        for tname, pts in world.targets.items():
            for x, y in pts:
                assert _reached_near(reach, origin, 0.05, x, y, 0.0), f"{world.name}: {tname} target ({x}, {y})"


def test_body_cannot_leave_the_building(default):
    _, free, origin = _body_reach(default)
    assert not (free[0].any() or free[-1].any() or free[:, 0].any() or free[:, -1].any())
    jj, ii = np.nonzero(free)
    assert origin[0] + ii.min() * 0.05 >= 0.25 and origin[0] + (ii.max() + 1) * 0.05 <= 110 - 0.25


def test_rooms_open_into_rooms_and_off_hallways(default):
    room_to_room = room_to_hall = 0
    for d in (a for a in default.areas if a.kind == "doorway"):
        x0, y0, x1, y1 = d.rect
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        if x1 - x0 < y1 - y0:  # a door in a wall along y: look left and right
            sides = [(cx - 0.5, cy), (cx + 0.5, cy)]
        else:
            sides = [(cx, cy - 0.5), (cx, cy + 0.5)]
        kinds = [_kind_at(default, x, y) for x, y in sides]
        if all(k == {"room"} for k in kinds):
            room_to_room += 1
        elif any("hallway" in k for k in kinds):
            room_to_hall += 1
    assert room_to_room >= 20 and room_to_hall >= 100


def test_default_floor_has_large_open_rooms_with_posts(default):
    large = []
    for name, rects in _rooms(default).items():
        best = max(rects, key=lambda r: (r[2] - r[0]) * (r[3] - r[1]))
        if _short_side(best) >= 9.5:
            large.append(best)
    assert len(large) >= 2
    seg = default.segments
    mid = np.column_stack([(seg[:, 0] + seg[:, 2]) / 2, (seg[:, 1] + seg[:, 3]) / 2])
    for x0, y0, x1, y1 in large:
        inside = (mid[:, 0] > x0 + 1.5) & (mid[:, 0] < x1 - 1.5) & (mid[:, 1] > y0 + 1.5) & (mid[:, 1] < y1 - 1.5)
        assert inside.sum() >= 4  # a column is a closed polygon of at least 4 sides


def test_round_posts_are_many_short_sides_in_hallways_or_rooms(default):
    seg = default.segments
    dx, dy = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
    length = np.hypot(dx, dy)
    ang = np.degrees(np.arctan2(np.abs(dy), np.abs(dx)))
    round_sides = (length < 0.1) & (ang > 10) & (ang < 80)
    assert round_sides.sum() >= 24 * 3
    for x0, y0, x1, y1 in seg[round_sides][::7]:
        assert _kind_at(default, (x0 + x1) / 2, (y0 + y1) / 2) & {"hallway", "room"}


def test_dead_end_stubs_leave_hallways(default):
    names = {a.name for a in default.areas if a.kind == "hallway"}
    stubs = [a.rect for a in default.areas if a.kind == "hallway"
             and sum(b.name == a.name for b in default.areas) == 1 and 5.0 <= _long_side(a.rect) <= 16.0]
    assert len(names) >= 7 and stubs


def test_targets_have_clearance_and_lie_mostly_in_rooms(default):
    assert len(default.targets) >= 3 and all(len(v) == 40 for v in default.targets.values())
    pts = np.array([p for v in default.targets.values() for p in v])
    assert clearance_many(default.segments, pts).min() >= 0.5 - 1e-6
    in_room = np.mean([_kind_at(default, x, y) == {"room"} for x, y in pts])
    assert 0.6 <= in_room < 1.0


def test_start_faces_along_its_hallway(default, small):
    for world in (default, small, load_world("corridor"), load_world("t-junction")):
        s = world.start
        hall = [a.rect for a in world.areas if a.kind == "hallway" and a.contains(np.array(s.x), np.array(s.y))]
        assert hall
        rect = max(hall, key=_long_side)
        along_x = rect[2] - rect[0] > rect[3] - rect[1]
        assert abs(math.cos(s.theta) if along_x else math.sin(s.theta)) == pytest.approx(1.0)


def test_truth_grid_labels_hallways_rooms_and_doors():
    walls = np.array([[0, 0, 10, 0], [10, 0, 10, 6], [10, 6, 0, 6], [0, 6, 0, 0]], dtype=float)
    world = World("boxes", walls, StartPose(1, 1), (0, 0, 10, 6), areas=(
        Area("room", (0, 0, 10, 6), "room-1"),
        Area("hallway", (0, 0, 10, 2), "hall-1"),
        Area("doorway", (4, 1.5, 5, 2.6), "door-1"),
    ))
    labels, origin = truth_grid(world, 1.0)
    assert labels.dtype == np.int8 and labels.shape == (6, 10) and origin == (0, 0)
    assert labels[0, 0] == TRUTH_HALLWAY and labels[1, 8] == TRUTH_HALLWAY
    assert labels[4, 4] == TRUTH_ROOM
    assert labels[2, 4] == TRUTH_DOORWAY  # the door beats the room
    assert labels[1, 4] == TRUTH_DOORWAY  # and the hallway

    corridor = load_world("corridor")
    labels, _ = truth_grid(corridor, 1.0)
    assert (labels == TRUTH_HALLWAY).sum() == pytest.approx(30 * 2.5, rel=0.2)
    assert (labels == TRUTH_ROOM).sum() == pytest.approx(30 * 5, rel=0.2)
    assert set(np.unique(labels)) <= {TRUTH_NONE, TRUTH_HALLWAY, TRUTH_ROOM, TRUTH_DOORWAY}


def test_truth_hallways_cover_hallway_floor_and_not_rooms(default):
    labels, origin = truth_grid(default, 1.0)
    hall = sum(1 for a in default.areas if a.kind == "hallway")
    assert hall and (labels == TRUTH_HALLWAY).sum() > 400
    # Room rectangles never overlap hallway rectangles.
    rooms = [a.rect for a in default.areas if a.kind == "room"]
    halls = [a.rect for a in default.areas if a.kind == "hallway"]
    for r in rooms:
        for h in halls:
            ox = min(r[2], h[2]) - max(r[0], h[0])
            oy = min(r[3], h[3]) - max(r[1], h[1])
            assert ox <= 1e-3 or oy <= 1e-3, (r, h)


def test_cli_writes_a_native_world(tmp_path, capsys):
    out = tmp_path / "floor.yaml"
    main(["--seed", "3", "--width", "30", "--height", "20", "--name", "tiny", "--out", str(out)])
    world = load_native(out)
    assert world.name == "tiny" and len(world.segments) > 100 and world.areas
    assert "segments" in capsys.readouterr().out


def test_unknown_option_is_refused():
    with pytest.raises(TypeError, match="unknown office option"):
        generate_office(1, 30, 20, hallway_colour="green")


def test_open_plan_floor_has_an_atrium_pillars_and_its_main_circulation_as_truth():
    from worlds.generator import generate_open_plan
    from worlds.raster import leaks
    from worlds.reach import body_space

    w = generate_open_plan(3)
    again = generate_open_plan(3)
    assert np.array_equal(w.segments, again.segments) and w.targets == again.targets  # a seed is a floor
    halls = [a for a in w.areas if a.kind == "hallway"]
    assert {a.name for a in halls} >= {"ring-south", "ring-north", "ring-west", "ring-east"}
    assert all(min(a.rect[2] - a.rect[0], a.rect[3] - a.rect[1]) >= 3.0 for a in halls)  # wide halls
    assert not leaks(w)
    reach = body_space(w, 0.4, 0.1)
    # every hall's centre is reachable by the body, and so is every target
    for a in halls:
        assert reach.near((a.rect[0] + a.rect[2]) / 2, (a.rect[1] + a.rect[3]) / 2, 0.5), a.name
    assert all(reach.at(x, y) for pts in w.targets.values() for x, y in pts)
    # few walls: pillars, desks and partitions, no rooms
    assert len(w.segments) < 400 and not [a for a in w.areas if a.kind == "room"]


def test_cli_writes_an_open_plan_floor_at_its_own_default_size(tmp_path):
    from worlds.generator import generate_open_plan

    out = tmp_path / "open.yaml"
    main(["--kind", "open-plan", "--seed", "2", "--out", str(out)])
    world, made = load_native(out), generate_open_plan(2)
    assert (world.width_m, world.height_m) == (60.0, 40.0)
    assert np.allclose(world.segments, made.segments) and world.targets == made.targets
    assert {a.name for a in world.areas if a.kind == "hallway"} == {a.name for a in made.areas}
