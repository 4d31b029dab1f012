import numpy as np
import pytest

from services.simulator.core import Simulator
from services.simulator.wanderer import Wanderer
from shared.config import Config
from shared.messages import Pose
from shared.perception import free_distance, free_distance_reference, free_distances
from tests.helpers.simulation import box_world, cluttered_world
from worlds import load_world


def test_free_distance_matches_the_marching_reference_in_clutter():
    cfg = Config()
    sim = Simulator(cluttered_world(), cfg)
    rng = np.random.default_rng(4)
    checked = 0
    while checked < 12:
        x, y, th = rng.uniform(1, 39), rng.uniform(1, 29), rng.uniform(-np.pi, np.pi)
        if sim.clearance(x, y) < 0.45:
            continue
        view = sim.reset("r", Pose(x, y, th))
        for direction in (0.0, 0.7, -1.2):
            fast = free_distance(view, 0.4, direction)
            assert fast == pytest.approx(free_distance_reference(view, 0.4, direction), abs=2e-3)
        checked += 1


def test_a_wall_half_a_metre_ahead_leaves_a_tenth_of_a_metre_for_the_body():
    sim = Simulator(box_world(30, 3), Config())
    view = sim.reset("r", Pose(29.5, 1.5, 0.0))  # body centre 0.5 m from the wall
    assert free_distance(view, 0.4) == pytest.approx(0.1, abs=1e-3)
    # sideways the hallway is 3 m wide: 1.5 m to each wall, 1.1 m for the body
    assert free_distances(view, 0.4, np.array([np.pi / 2]))[0] == pytest.approx(1.1, abs=1e-3)


def test_the_wanderer_tours_a_small_office_without_touching_a_wall():
    cfg = Config()
    sim = Simulator(load_world("small-office"), cfg)
    driver = Wanderer(cfg, seed=1)
    view = sim.reset("r")
    start = (view.pose.x, view.pose.y)
    far = 0.0
    for _ in range(400):
        view = sim.act(view.step, driver.decide(view))
        assert not view.collided
        far = max(far, np.hypot(view.pose.x - start[0], view.pose.y - start[1]))
    assert far > 5.0


def test_the_running_median_matches_its_per_beam_reference():
    r = np.random.default_rng(2).uniform(0.5, 25.0, 101)
    from shared.perception import running_median, running_median_reference

    assert np.array_equal(running_median(r), running_median_reference(r))
    # the selection network against the reference on every window of ties and orders of 0..3
    import itertools

    for window in itertools.product(range(4), repeat=5):
        w = np.array(window, dtype=np.float64)
        assert np.array_equal(running_median(w), running_median_reference(w)), window


def test_the_median_of_a_scans_residuals_is_numpys_median_to_the_bit():
    from shared.perception import median_of

    rng = np.random.default_rng(11)
    for n in list(range(1, 40)) + [599, 600, 660]:
        for values in (np.abs(rng.normal(0.0, 0.03, n)), np.round(rng.random(n), 1)):  # ties too
            assert median_of(values) == float(np.median(values)), n


def test_an_exact_scan_keeps_its_own_ranges():
    from shared.perception import robust_ranges

    view = Simulator(cluttered_world(), Config()).reset("r", Pose(20.0, 15.5, 0.4))
    assert np.mean(robust_ranges(view) == view.ranges_array().astype(np.float64)) > 0.99


def test_the_noise_estimate_finds_the_noise_of_a_view_and_none_in_an_exact_one():
    from shared.perception import noise_estimate, running_median

    for noise in (0.0, 0.03, 0.05):
        cfg = Config()
        cfg.laser.range_noise_m = noise
        view = Simulator(box_world(30, 3), cfg).reset("r", Pose(5.0, 1.5, 0.3), seed=2)
        r = view.ranges_array().astype(np.float64)
        assert noise_estimate(r, running_median(r), view.range_max) == pytest.approx(noise, abs=0.006)


def test_a_noisy_scan_is_read_through_its_medians():
    from shared.perception import robust_ranges

    cfg = Config()
    cfg.laser.range_noise_m = 0.03
    view = Simulator(box_world(30, 3), cfg).reset("r", Pose(5.0, 1.5, 0.0), seed=2)
    exact = Simulator(box_world(30, 3), Config()).reset("r", Pose(5.0, 1.5, 0.0)).ranges_array()
    near = exact < 5.0
    assert np.std((robust_ranges(view) - exact)[near]) < 0.75 * np.std((view.ranges_array() - exact)[near])


def test_noise_at_a_wall_the_body_touches_does_not_block_moving_away_from_it():
    # the body 1 mm from the wall on its right: 3 cm noise puts points of that wall inside the
    # body, which a reading that counts every point takes for a wall in every direction
    cfg = Config()
    cfg.laser.range_noise_m = 0.03
    sim = Simulator(box_world(30, 3), cfg)
    for seed in range(1, 6):
        view = sim.reset("r", Pose(5.0, 0.401, np.pi / 2), seed=seed)
        for direction in (0.0, 0.6, -0.6):  # straight off the wall, and 35 degrees either side of that
            assert free_distance(view, 0.4, direction) > 1.5


def test_a_question_asked_again_of_the_same_view_gets_the_answer_a_fresh_call_gives():
    import shared.perception as perception

    world = box_world(10.0, 6.0, extra=[[5.0, 0.0, 5.0, 2.5], [5.0, 3.5, 5.0, 6.0]])
    view = Simulator(world, Config()).reset("t", Pose(2.0, 3.0, 0.3))
    ask = np.random.default_rng(3).uniform(-np.pi, np.pi, 40)
    first = free_distances(view, 0.4, ask)
    first[:] = -1.0  # the caller's own copy
    assert np.array_equal(free_distances(view, 0.4, ask), perception._free_distances(view, 0.4, ask))
    assert np.array_equal(free_distances(view, 0.3, ask, 0.1), perception._free_distances(view, 0.3, ask, 0.1))
    moved = Simulator(world, Config()).reset("t", Pose(2.0, 2.0, 0.3))
    assert not np.array_equal(free_distances(moved, 0.4, ask), free_distances(view, 0.4, ask))


def test_probing_from_beside_the_robot_over_the_near_band_gives_the_dense_answer_to_the_bit():
    from shared.perception import free_distances_offsets, free_distances_offsets_reference

    cfg = Config()
    worlds = [cluttered_world(), box_world(10.0, 6.0, extra=[[5.0, 0.0, 5.0, 2.5], [5.0, 3.5, 5.0, 6.0]])]
    rng = np.random.default_rng(11)
    directions = np.linspace(-2.3, 2.3, 131)
    checked = 0
    for world, (w, h) in zip(worlds, ((40, 30), (10, 6))):
        sim = Simulator(world, cfg)
        tried = 0
        while tried < 15:
            x, y, th = rng.uniform(0.5, w - 0.5), rng.uniform(0.5, h - 0.5), rng.uniform(-np.pi, np.pi)
            if sim.clearance(x, y) < sim.radius + 0.05:
                continue
            view = sim.reset("r", Pose(x, y, th))
            shuffled = rng.uniform(-np.pi - 0.2, np.pi + 0.2, 60)  # unsorted, some past +-pi
            for radius, offsets in ((0.3, [0.0, 0.2, 0.4, -0.2, -0.4]), (0.25, [0.0]), (0.4, [1.5, -0.1])):
                for asked in (directions, shuffled, np.array([0.0])):
                    fast = free_distances_offsets(view, radius, asked, offsets)
                    dense = free_distances_offsets_reference(view, radius, asked, offsets)
                    assert np.array_equal(fast, dense)
                    checked += int((fast < view.range_max).sum())
            tried += 1
    assert checked > 1000  # the probes met walls, not only open range
