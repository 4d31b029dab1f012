"""The shipped presets: `--profile paper` (the paper's SemaFORR) and `--profile default` (ours)."""

import pytest

from services.cli import main
from shared.config import Config, ConfigError, decision_digest, load_config, profile_names


def test_the_shipped_profiles_are_paper_and_default():
    assert profile_names() == ["default", "paper"]


def test_the_default_profile_is_the_built_in_defaults_written_out():
    assert decision_digest(load_config(profile="default")) == decision_digest(Config())


def test_the_paper_profile_keeps_no_sensed_map_and_none_of_our_rescues():
    cfg = load_config(profile="paper")
    names = [e.cls for e in cfg.advisors.tier1 + cfg.advisors.tier3]
    assert not cfg.advisors.sensed_map
    assert "FindAWay" not in names and "Unwedge" not in names
    assert [e.cls for e in cfg.advisors.tier1] == ["Victory", "AvoidObstacles", "NotOpposite", "BehindYou", "Doorway",
                                                  "Enforcer", "GetOut"]
    assert {"UnlikelyField", "ConveyRotation", "TrailerLinear", "LeastAngleRotation"} <= set(names)
    assert all(e.weight == 1.0 for e in cfg.advisors.tier3)
    assert cfg.robot.body_width_m == 0.8 and cfg.laser.beams == 660 and cfg.laser.range_max_m == 25.0
    assert cfg.advisors.voters_aim_at == "waypoint" and cfg.navigation.placeholder_first  # the authors' code
    assert cfg.advisors.steer == "authors" and Config().advisors.steer == "nearest"  # AgentState::moveTowards
    assert Config().advisors.voters_aim_at == "target" and not Config().navigation.placeholder_first


def test_a_set_after_a_profile_changes_it():
    cfg = load_config(overrides=["robot.body_width_m=0.2"], profile="paper")
    assert cfg.robot.body_width_m == 0.2 and not cfg.advisors.sensed_map


def test_find_a_way_without_a_sensed_map_is_refused_in_one_line():
    with pytest.raises(ConfigError, match="advisors.tier1.FindAWay: FindAWay routes through the sensed map"):
        load_config(overrides=["advisors.sensed_map=false"])


@pytest.mark.parametrize("argv", [["config", "--profile", "nope"], ["--profile", "nope", "config"]])
def test_an_unknown_profile_is_one_line_naming_the_known_ones(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["semaforr: error: --profile 'nope': not a profile (known: default, paper)"]


def test_config_prints_the_paper_profile(capsys):
    assert main(["config", "--profile", "paper"]) == 0
    out = capsys.readouterr().out
    assert "advisors.sensed_map = False" in out
    assert "advisors.tier1.FindAWay" not in out and "advisors.tier1.Victory.class" in out


def test_the_paper_profile_leaves_out_the_placeholder_an_authors_target_list_begins_with(tmp_path):
    from worlds import WorldError, load_world, read_targets

    world = load_world("small-office", 0.4)
    listed = tmp_path / "target40test-1.conf"
    listed.write_text("1 1\n4 3\n6 2\n")
    paper, ours = load_config(profile="paper"), load_config(profile="default")
    assert read_targets(world, str(listed), paper.navigation.placeholder_first) == [(4.0, 3.0), (6.0, 2.0)]
    assert read_targets(world, str(listed), ours.navigation.placeholder_first) == [(1.0, 1.0), (4.0, 3.0), (6.0, 2.0)]
    assert read_targets(world, str(listed), True, False) == read_targets(world, str(listed), False, True)
    alone = tmp_path / "one.conf"
    alone.write_text("1 1\n")
    with pytest.raises(WorldError, match="placeholder_first leaves out the first entry, and the list has 1"):
        read_targets(world, str(alone), True)


def test_an_authors_target_file_beginning_at_1_1_runs_its_40_targets_in_both_profiles_and_other_lists_run_whole(tmp_path):
    from worlds import load_world, task_targets

    world = load_world("small-office", 0.4)
    theirs = tmp_path / "target40test-2.conf"
    theirs.write_text("1 1\n4 3\n6 2\n")
    mine = tmp_path / "mine.conf"
    mine.write_text("2 2\n4 3\n")
    for profile in ("default", "paper"):
        nav = load_config(profile=profile).navigation
        assert task_targets(world, str(theirs), nav) == [(4.0, 3.0), (6.0, 2.0)]
    ours = load_config(profile="default").navigation
    assert task_targets(world, str(mine), ours) == [(2.0, 2.0), (4.0, 3.0)]  # not the authors' placeholder
    listed = dict(world.targets)
    world.targets["starts-at-1-1"] = [(1.0, 1.0), (4.0, 3.0)]  # a world's own list (YAML), not a target file
    try:
        assert task_targets(world, "starts-at-1-1", ours) == [(1.0, 1.0), (4.0, 3.0)]
    finally:
        world.targets.clear(); world.targets.update(listed)
    travel_to_it = load_config(overrides=["navigation.authors_placeholder=false"]).navigation
    assert task_targets(world, str(theirs), travel_to_it) == [(1.0, 1.0), (4.0, 3.0), (6.0, 2.0)]


def test_a_menge_worlds_own_list_beginning_at_1_1_is_an_authors_list_taken_by_name(tmp_path):
    from worlds import load_world, task_targets
    from worlds.fuzz import TINY_MENGE

    (tmp_path / "tinyS.xml").write_bytes(TINY_MENGE)
    (tmp_path / "dimensions.conf").write_text("12 9 0.5\n")
    (tmp_path / "target40test-1.conf").write_text("1 1\n6.5 2\n8 7.25\n")
    world = load_world(str(tmp_path / "tinyS.xml"), 0.2)
    nav = load_config(profile="default").navigation
    assert task_targets(world, "target40test-1", nav) == [(6.5, 2.0), (8.0, 7.25)]
    assert task_targets(world, str(tmp_path / "target40test-1.conf"), nav) == [(6.5, 2.0), (8.0, 7.25)]
