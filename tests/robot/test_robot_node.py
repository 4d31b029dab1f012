"""`semaforr robot` alone against the fake ROS 2 robot, driven from the test over Zenoh."""

import pytest

from services.launch import spawn, stop
from services.simulator.client import SimClient
from shared.messages import Action
from tests.helpers.robot import QUICK, start_fake_robot

pytestmark = pytest.mark.integration


def test_with_a_localiser_on_tf_the_view_is_the_map_pose_whatever_the_odometry_says(endpoint, session_to):
    sets = [a for s in QUICK for a in ("--set", s)]
    robot = spawn(["robot", "--world", "small-office", "--run", "tf", "--listen", endpoint, "--pose", "tf", *sets])
    fake = None
    try:
        client = SimClient(session_to(endpoint), "tf")
        client.wait_ready(60)
        # a 20% wheel-scale error: odometry alone would put the robot 0.3 m off after 1.6 m
        fake = start_fake_robot(endpoint, "bridge", extra=["--tf", "--odom-scale-error", "0.2"])
        view = client.reset()
        assert (view.pose.x, view.pose.y, view.pose.theta) == pytest.approx((11.867, 5.809, 0.0), abs=1e-6)
        view = client.act(view.step, Action("forward", 4))
        assert view.pose.x == pytest.approx(11.867 + 1.6, abs=0.06) and view.pose.y == pytest.approx(5.809, abs=1e-3)
        view = client.act(view.step, Action("left", 2))
        assert view.pose.theta == pytest.approx(0.785398, abs=0.05) and view.step == 2
    finally:
        if fake is not None:
            fake.terminate()
            fake.wait(10)
        stop(robot)
