import math

import pytest

import numpy as np

from services.simulator.core import ActionRefused, Simulator, first_contact_reference
from shared.messages import Action, Pose
from tests.helpers.simulation import box_world, cluttered_world, random_actions
from worlds.raster import clearance


def test_the_body_never_passes_through_a_wall(config):
    world = cluttered_world()
    sim = Simulator(world, config)
    view = sim.reset("r", Pose(1.5, 1.5, 0.3))
    collisions = 0
    for action in random_actions(1500, seed=5):
        view = sim.act(view.step, action)
        collisions += view.collided
        assert clearance(world, view.pose.x, view.pose.y) >= config.robot.radius_m - 1e-9
    assert collisions > 10  # the walk really did run into things


def test_a_move_into_a_wall_stops_at_contact_and_says_so(config):
    sim = Simulator(box_world(), config)
    view = sim.reset("r", Pose(27.0, 1.5, 0.0))
    view = sim.act(0, Action("forward", 5))  # 3.2 m, but the wall is 3 m ahead
    assert view.collided
    assert view.pose.x == pytest.approx(30.0 - 0.4 - config.sim.contact_gap_m, abs=1e-6)
    assert view.step == 1


def test_sim_time_advances_by_each_actions_duration(config):
    sim = Simulator(box_world(), config)
    view = sim.reset("r")
    view = sim.act(0, Action("forward", 3))  # 0.8 m at 1 m/s
    assert view.sim_time_s == pytest.approx(0.8)
    view = sim.act(1, Action("left", 3))  # 90 degrees at 1 rad/s
    assert view.sim_time_s == pytest.approx(0.8 + math.pi / 2)
    assert view.pose.theta == pytest.approx(math.pi / 2)
    view = sim.act(2, Action("pause", 0))
    assert view.sim_time_s == pytest.approx(0.8 + math.pi / 2 + 1 / 15)


def test_same_seed_and_actions_give_the_same_views_bit_for_bit(config):
    config.sim.motion_noise = 0.05
    config.sim.turn_noise_rad = 0.01
    config.laser.range_noise_m = 0.02
    world = cluttered_world()

    def run(seed):
        sim = Simulator(world, config)
        views = [sim.reset("r", None, seed)]
        for a in random_actions(200, seed=9):
            views.append(sim.act(views[-1].step, a))
        return views

    a, b, c = run(11), run(11), run(12)
    assert a == b
    assert a != c


def test_an_action_outside_the_action_set_is_refused(config):
    sim = Simulator(box_world(), config)
    sim.reset("r")
    with pytest.raises(ActionRefused, match="forward size 6 is outside the action set"):
        sim.act(0, Action("forward", 6))
    with pytest.raises(ActionRefused, match="left size 4 is outside"):
        sim.act(0, Action("left", 4))


def test_a_stale_step_is_refused_and_nothing_moves(config):
    sim = Simulator(box_world(), config)
    view = sim.reset("r")
    sim.act(0, Action("forward", 2))
    with pytest.raises(ActionRefused, match="step 0 does not answer the current view 1"):
        sim.act(0, Action("forward", 2))
    assert sim.step == 1 and sim.pose.x == pytest.approx(view.pose.x + 0.4)


def test_a_start_inside_a_wall_is_refused(config):
    sim = Simulator(box_world(), config)
    with pytest.raises(ActionRefused, match="no free space"):
        sim.reset("r", Pose(0.1, 1.5, 0.0))


# a hallway 2 m wide (y 0-2) below an office; the office's door, 0.87 m wide, spans x 4.0-4.87
DOORWAY = box_world(12.0, 6.0, extra=[[0.0, 2.0, 4.0, 2.0], [4.87, 2.0, 12.0, 2.0], [4.0, 2.0, 4.0, 6.0],
                                      [7.0, 2.0, 7.0, 6.0]])


def test_a_body_leaving_a_doorway_at_an_angle_stops_at_the_jamb_corner(config):
    # pymunk's thick segment query misses the jamb's end point (4.87, 2) here and lets the disc
    # through the wall to y = 1.6, 2.1 m on (GCWorld under range noise)
    sim = Simulator(DOORWAY, config)
    moved, collided = sim.sweep(4.4, 1.997, -0.189, 3.2)
    assert collided
    assert moved == pytest.approx(first_contact_reference(DOORWAY.segments, 4.4, 1.997, -0.189, 0.4, 3.2)
                                  - config.sim.contact_gap_m, abs=2e-4)
    assert moved < 0.1


def test_a_body_that_touches_a_wall_can_move_away_from_it(config):
    # 0.4 m below the wall y = 2: touching it; pymunk reported the wall at alpha 0 for every move
    sim = Simulator(DOORWAY, config)
    assert sim.sweep(6.476, 1.6, -0.189, 3.2) == (3.2, False)  # away from it, slightly
    assert sim.sweep(6.476, 1.6, 0.3, 3.2) == (0.0, True)  # into it: stays put


def test_the_sweep_agrees_with_the_slow_reference_everywhere(config):
    world = cluttered_world(seed=7, n_posts=30)
    sim = Simulator(world, config)
    rng = np.random.default_rng(11)
    checked = 0
    while checked < 25:
        x, y, th = rng.uniform(1, 39), rng.uniform(1, 29), rng.uniform(-math.pi, math.pi)
        if sim.clearance(x, y) < sim.radius:
            continue
        moved, collided = sim.sweep(x, y, th, 3.2)
        ref = first_contact_reference(world.segments, x, y, th, sim.radius, 3.2, step=1e-3)
        if math.isinf(ref):
            assert not collided and moved == 3.2
        else:
            assert collided and moved == pytest.approx(max(0.0, ref - config.sim.contact_gap_m), abs=2e-3)
        checked += 1
