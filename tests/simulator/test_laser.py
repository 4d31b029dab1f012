import numpy as np

from services.simulator.laser import Laser, reference_scan
from tests.helpers.simulation import box_world, cluttered_world


def laser_for(world, config):
    las = config.laser
    return Laser(world.segments, las.angle_min_rad, las.angle_increment_rad, las.beams, las.range_max_m)


def ref_for(world, config, x, y, th):
    las = config.laser
    return reference_scan(world.segments, x, y, th, las.angle_min_rad, las.angle_increment_rad, las.beams,
                          las.range_max_m)


def test_fast_laser_matches_the_exact_reference_in_clutter(config):
    world = cluttered_world()
    laser = laser_for(world, config)
    rng = np.random.default_rng(1)
    for _ in range(25):
        x, y, th = rng.uniform(0.5, 39.5), rng.uniform(0.5, 29.5), rng.uniform(-np.pi, np.pi)
        assert np.abs(laser.scan(x, y, th) - ref_for(world, config, x, y, th)).max() < 1e-6


def test_a_long_hallway_reads_range_max_beyond_the_laser(config):
    world = box_world(60.0, 3.0)
    r = laser_for(world, config).scan(2.0, 1.5, 0.0)
    assert r[config.laser.beams // 2] == config.laser.range_max_m
    assert np.isclose(r[0], ref_for(world, config, 2.0, 1.5, 0.0)[0])


def test_a_wall_behind_the_robot_is_not_seen_and_wrapping_walls_are(config):
    # the robot faces +x; the wall at x = 1 behind it spans bearings across +-pi
    world = box_world(30.0, 3.0)
    laser = laser_for(world, config)
    for th in (0.0, np.pi, -np.pi + 1e-9, np.pi / 2, 3.0):
        assert np.abs(laser.scan(1.0, 1.5, th) - ref_for(world, config, 1.0, 1.5, th)).max() < 1e-6


def test_a_beam_through_a_shared_vertex_does_not_slip_between_two_pieces(config):
    # a wall cut into many short pieces, seen head-on so beams meet vertices exactly
    xs = np.linspace(-10, 10, 201)
    pieces = np.array([[xs[i], 5.0, xs[i + 1], 5.0] for i in range(200)])
    las = config.laser
    laser = Laser(pieces, las.angle_min_rad, las.angle_increment_rad, las.beams, las.range_max_m)
    r = laser.scan(0.0, 0.0, np.pi / 2)
    rel = las.angle_min_rad + las.angle_increment_rad * np.arange(las.beams)
    expected = np.where(np.abs(5.0 / np.cos(rel)) * np.abs(np.sin(rel)) <= 10.0, 5.0 / np.abs(np.cos(rel)), 25.0)
    expected = np.minimum(expected, 25.0)
    visible = np.abs(rel) < np.arctan2(10, 5) - 1e-3
    assert np.abs(r[visible] - expected[visible]).max() < 1e-9


def test_a_jittered_scan_matches_the_exact_reference_at_the_jittered_bearings(config):
    world = cluttered_world()
    laser = laser_for(world, config)
    las = config.laser
    rng = np.random.default_rng(5)
    for _ in range(15):
        x, y, th = rng.uniform(0.5, 39.5), rng.uniform(0.5, 29.5), rng.uniform(-np.pi, np.pi)
        cap = 0.45 * las.angle_increment_rad
        jitter = np.clip(rng.normal(0.0, 0.002, las.beams), -cap, cap)
        slow = reference_scan(world.segments, x, y, th, las.angle_min_rad, las.angle_increment_rad, las.beams,
                              las.range_max_m, jitter)
        assert np.abs(laser.scan(x, y, th, jitter) - slow).max() < 1e-6
