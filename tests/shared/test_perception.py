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
