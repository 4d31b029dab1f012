"""The robot service's core with plain calls: a robot's samples in, views and velocity commands
out. A tiny unicycle in a box world stands in for the robot (time is a number here)."""

import math

import numpy as np
import pytest

from services.robot.core import (Drive, PoseSample, RobotRefused, Scan, TfTree, check_laser, clearance_ahead,
                                 view_ranges)
from services.simulator.laser import Laser
from shared.config import Config, apply_overrides
from shared.messages import Action, Pose
from tests.helpers.simulation import box_world

RATE = 15.0


class Bench:
    """A kinematic robot in a 30 m x 3 m box, odometry starting at 0, 0, 0, sampled at 15 Hz."""

    def __init__(self, cfg: Config, world=None, start=(2.0, 1.5, 0.0)):
        self.cfg = cfg
        self.world = world or box_world()
        las = cfg.laser
        self.laser = Laser(self.world.segments, las.angle_min_rad, las.angle_increment_rad, las.beams,
                           las.range_max_m, las.range_min_m)
        self.true = list(start)
        self.start = start
        self.now = 100.0
        self.drive = Drive(cfg, Pose(*start))
        self.commands: list[tuple[float, float, float]] = []
        self.sample()

    def odom(self):
        x0, y0, t0 = self.start
        x, y, th = self.true
        c, s = math.cos(-t0), math.sin(-t0)
        return c * (x - x0) - s * (y - y0), s * (x - x0) + c * (y - y0), th - t0

    def sample(self, scan=True, pose=True):
        if scan:
            r = self.laser.scan(*self.true)
            las = self.cfg.laser
            self.drive.observe_scan(Scan(self.now, self.now, las.angle_min_rad, las.angle_increment_rad,
                                         las.range_min_m, las.range_max_m, r.astype(np.float32)))
        if pose:
            self.drive.observe_pose(PoseSample(self.now, self.now, *self.odom()))

    def run(self, step, action, max_s=20.0, samples=True):
        """Drive one action to its view: commands at the command rate, samples at 15 Hz."""
        self.drive.begin(step, action, self.now)
        dt = 1.0 / self.cfg.robot.command_rate_hz
        next_sample = self.now
        while not self.drive.ready(self.now):
            v, w = self.drive.command(self.now)
            self.commands.append((self.now, v, w))
            x, y, th = self.true
            self.true = [x + v * dt * math.cos(th), y + v * dt * math.sin(th), th + w * dt]
            self.now += dt
            if samples and self.now >= next_sample:
                self.sample()
                next_sample += 1.0 / RATE
            assert self.now < 100.0 + max_s + 1000, "the action never ended"
            if not samples and self.now - next_sample > max_s:
                break
        return self.drive.finish(self.now) if self.drive.ready(self.now) else None


def test_a_forward_move_keeps_the_speed_and_acceleration_limits_and_ends_within_tolerance():
    b = Bench(Config())
    view0 = b.drive.reset("r", b.now)
    assert (view0.pose.x, view0.pose.y, view0.pose.theta) == pytest.approx((2.0, 1.5, 0.0))
    view = b.run(0, Action("forward", 4))  # 1.6 m
    r = b.cfg.robot
    speeds = [v for _, v, _ in b.commands]
    assert max(speeds) <= r.max_linear_speed_m_s + 1e-12
    steps = np.diff([0.0, *speeds])
    assert steps.max() <= r.max_linear_accel_m_s2 / r.command_rate_hz + 1e-9
    assert abs(view.pose.x - 3.6) <= r.position_tolerance_m + 0.03 and not view.collided
    assert view.step == 1 and view.action == Action("forward", 4) and view.sim_time_s > 1.6 / r.max_linear_speed_m_s
    assert b.drive.command(b.now) == (0.0, 0.0)  # between actions: zero


def test_a_rotation_turns_the_asked_angle_on_odometry():
    b = Bench(Config())
    b.drive.reset("r", b.now)
    view = b.run(0, Action("left", 3))  # 90 degrees
    assert view.pose.theta == pytest.approx(math.pi / 2, abs=b.cfg.robot.heading_tolerance_rad + 0.02)
    view = b.run(1, Action("right", 1))  # 15 degrees back
    assert view.pose.theta == pytest.approx(math.pi / 2 - math.radians(15), abs=0.05)
    assert max(abs(w) for _, _, w in b.commands) <= b.cfg.robot.max_angular_speed_rad_s + 1e-12


def test_an_obstruction_inside_the_body_margin_stops_the_move_and_the_view_says_collided():
    b = Bench(Config(), start=(27.0, 1.5, 0.0))  # 3 m from the end wall; the move asks 3.2 m
    b.drive.reset("r", b.now)
    view = b.run(0, Action("forward", 5))
    clearance = 30.0 - view.pose.x - b.cfg.robot.radius_m
    assert view.collided and 0.0 < clearance <= b.cfg.robot.stop_margin_m + 0.05
    assert view.pose.x < 27.0 + 3.2 - 0.5


def test_a_pause_lasts_until_the_next_scan():
    b = Bench(Config())
    b.drive.reset("r", b.now)
    view = b.run(0, Action("pause", 0))
    assert view.pose == pytest.approx(Pose(2.0, 1.5, 0.0)) and not view.collided
    assert 0 < view.sim_time_s <= 1.0 / RATE + 0.06


def test_the_watchdog_zeroes_the_command_when_the_pose_stops_coming_and_no_view_is_made():
    b = Bench(Config())
    b.drive.reset("r", b.now)
    b.drive.begin(0, Action("forward", 5), b.now)
    assert b.drive.command(b.now)[0] > 0
    b.now += b.cfg.robot.pose_stale_s + 0.01  # the robot's publisher died
    assert b.drive.command(b.now) == (0.0, 0.0)
    assert b.drive.motion.cut_short and "watchdog" in b.drive.motion.why
    assert not b.drive.ready(b.now)
    with pytest.raises(RobotRefused, match=r"^the newest scan from the robot is 0\.26 s old"):
        b.drive.finish(b.now)


def test_a_stale_scan_is_refused_in_one_line():
    b = Bench(Config())
    b.now += 1.0
    with pytest.raises(RobotRefused) as exc:
        b.drive.reset("r", b.now)
    assert "\n" not in str(exc.value) and "robot.scan_stale_s" in str(exc.value)


def test_a_pose_and_a_scan_stamped_too_far_apart_are_refused():
    b = Bench(Config())
    b.drive.observe_pose(PoseSample(b.now - 0.5, b.now, *b.odom()))  # arrives now, stamped half a second ago
    with pytest.raises(RobotRefused, match="stamped 0.500 s apart"):
        b.drive.reset("r", b.now)


def test_an_act_that_does_not_answer_the_current_view_is_refused():
    b = Bench(Config())
    b.drive.reset("r", b.now)
    with pytest.raises(RobotRefused, match="does not answer the current view 0"):
        b.drive.begin(3, Action("pause", 0), b.now)
    with pytest.raises(RobotRefused, match="outside the action set"):
        b.drive.begin(0, Action("forward", 9), b.now)


def test_a_laser_with_fewer_beams_is_refused_naming_the_sets_that_make_the_config_follow_it():
    robot_laser = apply_overrides(Config(), ["laser.beams=270", f"laser.angle_increment_rad={math.radians(1.0)!r}",
                                             "laser.range_max_m=12.0"])
    b = Bench(robot_laser)
    with pytest.raises(RobotRefused) as exc:
        check_laser(b.drive.scan, Config())
    msg = str(exc.value)
    assert "270 beams" in msg and "--set laser.beams=270" in msg and "--set laser.range_max_m=12.0" in msg
    view = b.drive.reset("r", b.now)  # the config follows the robot: its beams, as they are
    assert view.beams == 270 and view.range_max == 12.0
    assert np.array_equal(view.ranges_array(), b.drive.scan.ranges.astype("<f4"))


def test_no_return_beams_report_range_max_and_too_close_reports_range_min():
    s = Scan(0.0, 0.0, -0.01, 0.01, 0.1, 25.0, np.array([np.inf, np.nan, 30.0, 0.05, -np.inf, 3.0], np.float32))
    assert view_ranges(s).tolist() == pytest.approx([25.0, 25.0, 25.0, 25.0, 0.1, 3.0])


def test_clearance_ahead_is_what_the_disc_can_travel_before_touching_a_point():
    # a wall 2 m straight ahead (three beams): the 0.4 m disc touches it after 1.6 m
    s = Scan(0.0, 0.0, -0.5, 0.5, 0.0, 25.0, np.array([2.0, 2.0, 2.0], np.float32))
    assert clearance_ahead(s, 0.4) == pytest.approx(1.6)
    side = Scan(0.0, 0.0, -0.5, 0.5, 0.0, 25.0, np.array([25.0, 25.0, 1.0], np.float32))  # 0.48 m aside: passes
    assert clearance_ahead(side, 0.4) == math.inf


def test_odometry_is_laid_on_the_world_at_the_first_reset():
    b = Bench(Config(), start=(5.0, 1.5, 0.3))
    view = b.drive.reset("r", b.now)
    assert (view.pose.x, view.pose.y, view.pose.theta) == pytest.approx((5.0, 1.5, 0.3))
    view = b.run(0, Action("forward", 3))
    assert (view.pose.x, view.pose.y) == pytest.approx((5.0 + 0.8 * math.cos(0.3), 1.5 + 0.8 * math.sin(0.3)),
                                                       abs=0.04)


def test_the_tf_chain_map_odom_base_link_gives_the_pose_in_the_map():
    tf = TfTree()
    tf.add("map", "odom", 1.0, 2.0, math.pi / 2, 10.0)
    tf.add("odom", "base_link", 1.0, 0.0, 0.0, 10.5)
    (x, y, th), stamp = tf.lookup("map", "base_link")
    assert (x, y, th) == pytest.approx((1.0, 3.0, math.pi / 2)) and stamp == 10.0
    assert tf.lookup("map", "base_laser") is None


def test_a_lone_spurious_short_beam_ahead_does_not_stop_a_move():
    r = np.full(9, 25.0, np.float32)
    r[4] = 0.45  # straight ahead, 5 cm in front of the body: dust, a mixed pixel
    assert clearance_ahead(Scan(0.0, 0.0, -0.02, 0.005, 0.0, 25.0, r), 0.4) == math.inf


def test_a_speed_limit_of_zero_is_refused_in_one_line_naming_the_setting():
    from shared.config import ConfigError

    with pytest.raises(ConfigError, match=r"^robot.max_linear_speed_m_s: must be > 0, got 0$"):
        apply_overrides(Config(), ["robot.max_linear_speed_m_s=0"])


def test_an_action_that_may_outlast_the_clients_request_is_refused_in_one_line():
    from shared.config import ConfigError

    with pytest.raises(ConfigError, match=r"^robot.action_timeout_s \+ robot.stale_wait_s: must be <= "
                                          r"bus.request_timeout_s \(10 s; a client gives up on an action then\), "
                                          r"got 30 \+ 2$"):
        Drive(apply_overrides(Config(), ["robot.action_timeout_s=30"]), Pose(0.0, 0.0, 0.0))
