import math

import numpy as np
import pytest

from services.cli import main
from worlds import read_targets
from worlds.model import StartPose, World
from worlds.reach import body_space
from worlds.targets import TargetsError, draw_targets


def rooms(door: float) -> World:
    """Two 10 m x 10 m rooms joined by a doorway in the wall x = 10; the start in the west one."""
    lo, hi = 5.0 - door / 2, 5.0 + door / 2
    segs = [[0, 0, 20, 0], [20, 0, 20, 10], [20, 10, 0, 10], [0, 10, 0, 0], [10, 0, 10, lo], [10, hi, 10, 10]]
    return World("rooms", np.array(segs, float), StartPose(5, 5, 0), (0, 0, 20, 10))


def test_a_floor_without_target_lists_gets_lists_the_body_can_reach_a_gap_apart_and_away_from_the_start():
    world = rooms(1.2)
    space = body_space(world, 0.4, 0.05)
    lists = draw_targets(space, (5.0, 5.0), lists=3, count=30, seed=4, min_gap_m=1.0, start_gap_m=2.0)
    assert [len(t) for t in lists] == [30, 30, 30]
    for pts in lists:
        assert all(space.at(x, y) for x, y in pts)  # the body's centre can stand on each
        assert all(math.hypot(x - 5.0, y - 5.0) >= 2.0 for x, y in pts)
        assert all(math.dist(a, b) >= 1.0 for i, a in enumerate(pts) for b in pts[i + 1:])
    # both rooms get targets: the draw is over all the free space the body reaches
    assert any(x > 10.5 for pts in lists for x, _ in pts) and any(x < 9.5 for pts in lists for x, _ in pts)


def test_the_same_seed_draws_the_same_lists_and_another_seed_other_ones():
    space = body_space(rooms(1.2), 0.4, 0.05)
    a = draw_targets(space, (5.0, 5.0), 2, 10, seed=7)
    assert a == draw_targets(space, (5.0, 5.0), 2, 10, seed=7)
    assert a != draw_targets(space, (5.0, 5.0), 2, 10, seed=8)


def test_a_room_behind_a_door_narrower_than_the_body_gets_no_target():
    space = body_space(rooms(0.7), 0.4, 0.05)
    pts = draw_targets(space, (5.0, 5.0), 1, 25, seed=0)[0]
    assert all(x < 10.0 for x, _ in pts)


def test_more_targets_than_fit_a_gap_apart_is_refused_with_the_reason():
    space = body_space(rooms(1.2), 0.4, 0.05)
    with pytest.raises(TargetsError, match="only .* of 1000 targets fit 1.0 m apart"):
        draw_targets(space, (5.0, 5.0), 1, 1000, seed=0)


def test_the_command_writes_target_files_every_task_command_reads(tmp_path, capsys):
    out = tmp_path / "lists"
    assert main(["world", "targets", "small-office", "--out", str(out), "--lists", "2", "--count", "8",
                 "--seed", "3", "--resolution", "0.05"]) == 0
    assert "targets-2.conf" in capsys.readouterr().out
    from worlds import load_world

    world = load_world("small-office", 0.4)
    pts = read_targets(world, str(out / "targets-1.conf"))
    assert len(pts) == 8
    space = body_space(world, 0.4, 0.05)
    assert all(space.at(x, y) for x, y in pts)
    assert (out / "targets-1.conf").read_text().startswith("# 8 targets for small-office, list 1 of 2")


def test_the_command_says_which_world_cannot_hold_the_lists_asked_for(tmp_path, capsys):
    assert main(["world", "targets", "small-office", "--out", str(tmp_path), "--lists", "1", "--count", "5000",
                 "--resolution", "0.05"]) == 2
    err = capsys.readouterr().err
    assert "small-office" in err and "targets fit" in err
