"""SemaFORR/Menge scene XML: small scenes (tests.helpers.world_files), laid out the way GCWorld's file is."""

from __future__ import annotations


import numpy as np
import pytest

from tests.helpers.world_files import GROUPS, OBSTACLES, scene, write_scene
from worlds import load_world
from worlds.menge import load_menge
from worlds.model import WorldError

def test_small_scene_loads_walls_start_laser_and_targets(tmp_path):
    path = write_scene(tmp_path)
    (tmp_path / "dimensions.conf").write_text("# length width granularity (metres)\n# 5 5 1\n12 9 0.5 7\n")
    (tmp_path / "target-b.conf").write_text("1 1\n3\t4\n")
    (tmp_path / "target-a.conf").write_text("6.5 2\n\n8 7.25\n9 1\n")

    world = load_menge(path)

    assert world.name == "tiny"
    assert len(world.segments) == 4 + 1 + 2
    expected = {(0, 0, 10, 0), (10, 0, 10, 8), (10, 8, 0, 8), (0, 8, 0, 0), (5, 0, 5, 3),
                (7, 8, 7, 6), (7, 6, 9, 6)}
    assert {tuple(float(v) for v in row) for row in world.segments} == expected
    assert (world.start.x, world.start.y, world.start.theta) == (2.0, 4.0, 0.0)
    assert world.bounds == (0.0, 0.0, 10.0, 8.0)  # the walls' extent, not dimensions.conf's 12 x 9
    assert world.laser is not None
    assert world.laser.angle_min == pytest.approx(-1.91986)
    assert world.laser.angle_increment == pytest.approx(0.005817)
    assert world.laser.beams == 660  # GCWorld's profile
    assert world.laser.range_max == 25.0
    assert list(world.targets) == ["target-a", "target-b"]
    assert world.targets["target-a"] == [(6.5, 2.0), (8.0, 7.25), (9.0, 1.0)]
    assert world.targets["target-b"] == [(1.0, 1.0), (3.0, 4.0)]
    assert world.source == str(path)


def test_scene_without_dimensions_takes_the_walls_extent_as_bounds(tmp_path):
    world = load_menge(write_scene(tmp_path))
    assert world.bounds == (0.0, 0.0, 10.0, 8.0)
    assert world.targets == {}


def test_closed_two_vertex_wall_is_one_segment_not_two(tmp_path):
    obstacles = """<ObstacleSet type="explicit" class="1">
        <Obstacle closed="1"><Vertex p_x="0" p_y="0"/><Vertex p_x="4" p_y="0"/></Obstacle>
    </ObstacleSet>"""
    world = load_menge(write_scene(tmp_path, scene(obstacles=obstacles)))
    assert world.segments.tolist() == [[0.0, 0.0, 4.0, 0.0]]


def test_laser_comes_from_first_profile_carrying_it_when_selector_names_none(tmp_path):
    groups = """<AgentGroup><Generator type="explicit"><Agent p_x="2" p_y="4"/></Generator></AgentGroup>"""
    profiles = """<AgentProfile name="plain"><Common r="0.2"/></AgentProfile>
        <AgentProfile name="robot"><Common start_angle="-1" end_angle="1" increment="0.5" range_max="8"/></AgentProfile>"""
    world = load_menge(write_scene(tmp_path, scene(profiles=profiles, groups=groups)))
    assert world.laser is not None
    assert (world.laser.angle_min, world.laser.beams, world.laser.range_max) == (-1.0, 4, 8.0)


def test_scene_without_laser_limits_has_no_laser(tmp_path):
    world = load_menge(write_scene(tmp_path, scene(profiles="")))
    assert world.laser is None


def test_vertex_with_a_non_number_names_the_obstacle_and_attribute(tmp_path):
    bad = OBSTACLES.replace('<Vertex p_x="5" p_y="3"/>', '<Vertex p_x="five" p_y="3"/>')
    path = write_scene(tmp_path, scene(obstacles=bad))
    with pytest.raises(WorldError) as err:
        load_menge(path)
    assert err.value.path == str(path)
    assert err.value.field == "ObstacleSet[0]/Obstacle[1]/Vertex[1]@p_x"
    assert "expected a number, got 'five'" in str(err.value)
    assert "tinyS.xml" in str(err.value)


def test_vertex_missing_an_attribute_names_it(tmp_path):
    bad = OBSTACLES.replace('<Vertex p_x="9" p_y="6"/>', '<Vertex p_x="9"/>')
    with pytest.raises(WorldError) as err:
        load_menge(write_scene(tmp_path, scene(obstacles=bad)))
    assert err.value.field == "ObstacleSet[0]/Obstacle[2]/Vertex[2]@p_y"
    assert "missing attribute" in err.value.problem


def test_obstacle_with_a_single_vertex_is_refused(tmp_path):
    bad = OBSTACLES.replace('<Vertex p_x="5" p_y="0"/><Vertex p_x="5" p_y="3"/>', '<Vertex p_x="5" p_y="0"/>')
    with pytest.raises(WorldError) as err:
        load_menge(write_scene(tmp_path, scene(obstacles=bad)))
    assert err.value.field == "ObstacleSet[0]/Obstacle[1]"
    assert "at least 2" in err.value.problem


def test_scene_with_agent_group_but_no_agent_says_where_the_start_should_be(tmp_path):
    groups = """<AgentGroup><ProfileSelector type="const" name="group1"/>
        <Generator type="explicit"></Generator></AgentGroup>"""
    path = write_scene(tmp_path, scene(groups=groups))
    with pytest.raises(WorldError) as err:
        load_menge(path)
    assert err.value.path == str(path)
    assert err.value.field == "AgentGroup[0]/Generator/Agent"
    assert "no <Agent p_x p_y>" in err.value.problem


def test_scene_whose_only_agent_group_is_commented_out_has_no_start(tmp_path):
    groups = "<!-- <AgentGroup><Generator><Agent p_x='1' p_y='1'/></Generator></AgentGroup> -->"
    with pytest.raises(WorldError) as err:
        load_menge(write_scene(tmp_path, scene(groups=groups)))
    assert err.value.field == "AgentGroup"
    assert "no <AgentGroup>" in err.value.problem


def test_agent_with_a_non_number_position_names_it(tmp_path):
    groups = GROUPS.replace('<Agent p_x="2" p_y="4"/>', '<Agent p_x="2" p_y="north"/>')
    with pytest.raises(WorldError) as err:
        load_menge(write_scene(tmp_path, scene(groups=groups)))
    assert err.value.field == "AgentGroup[0]/Generator/Agent[0]@p_y"
    assert "'north'" in err.value.problem


def test_file_that_is_not_xml_reports_the_line(tmp_path):
    path = write_scene(tmp_path, '<?xml version="1.0"?>\n<Experiment>\n  <ObstacleSet>\n</Experiment>\n')
    with pytest.raises(WorldError) as err:
        load_menge(path)
    assert err.value.path == str(path)
    assert err.value.field == "<xml>"
    assert "not valid XML at line 4" in err.value.problem


def test_root_other_than_experiment_is_refused(tmp_path):
    with pytest.raises(WorldError) as err:
        load_menge(write_scene(tmp_path, "<Scene><ObstacleSet/></Scene>"))
    assert err.value.field == "<root>"
    assert "<Experiment>" in err.value.problem and "<Scene>" in err.value.problem


def test_scene_without_obstacles_has_no_walls(tmp_path):
    with pytest.raises(WorldError) as err:
        load_menge(write_scene(tmp_path, scene(obstacles="<ObstacleSet type='explicit'/>")))
    assert err.value.field == "ObstacleSet"
    assert "no <Obstacle>" in err.value.problem


def test_bad_target_line_names_the_file_and_line(tmp_path):
    path = write_scene(tmp_path)
    conf = tmp_path / "target40test-1.conf"
    conf.write_text("1 1\n3 4\n5,6\n")
    with pytest.raises(WorldError) as err:
        load_menge(path)
    assert err.value.path == f"{conf}:3"
    assert err.value.field == "targets.target40test-1[2]"
    assert "'5,6'" in err.value.problem


def test_bad_dimensions_line_names_the_file_and_line(tmp_path):
    path = write_scene(tmp_path)
    (tmp_path / "dimensions.conf").write_text("# comment\nwide 9 0.5\n")
    with pytest.raises(WorldError) as err:
        load_menge(path)
    assert err.value.path.endswith("dimensions.conf:2")
    assert "two numbers" in err.value.problem


def test_start_inside_a_wall_is_refused_by_load_world(tmp_path):
    groups = GROUPS.replace('<Agent p_x="2" p_y="4"/>', '<Agent p_x="5" p_y="2"/>')  # on the inner wall
    path = write_scene(tmp_path, scene(groups=groups))
    with pytest.raises(WorldError) as err:
        load_world(path)
    assert err.value.path == str(path)
    assert err.value.field == "start"
    assert "no free space at (5, 2)" in err.value.problem


def test_load_world_takes_the_scene_folder(tmp_path):
    write_scene(tmp_path)
    world = load_world(tmp_path)
    assert world.name == "tiny" and len(world.segments) == 7


def test_floor_of_gcworld_size_parses_whole(tmp_path):
    # speed is a benchmark's business, never a test's (a timed assertion failed under load)
    rng = np.random.default_rng(5)
    n = 9000
    pts = rng.uniform(0, 100, size=(n, 4))
    body = "\n".join(f'\t<Obstacle closed="1">\n\t<Vertex p_x="{a:.8f}" p_y="{b:.8f}" />\n'
                     f'\t<Vertex p_x="{c:.8f}" p_y="{d:.8f}" />\n\t</Obstacle>' for a, b, c, d in pts)
    path = write_scene(tmp_path, scene(obstacles=f'<ObstacleSet type="explicit" class="1">\n{body}\n</ObstacleSet>'))
    world = load_menge(path)
    assert len(world.segments) == n
    np.testing.assert_allclose(world.segments, np.round(pts, 8))
