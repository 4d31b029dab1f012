"""The five services with `semaforr robot` in the simulator's place, against the fake ROS 2 robot,
as separate OS processes over Zenoh on loopback (explicit endpoints, multicast scouting off).
The robot runs in real time, so these runs are not bit-identical; decisions still answer one
step each."""

import signal
import struct
import time

import numpy as np
import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from services.recorder import ros2
from services.robot.wire import ODOM, SCAN, TWIST, parse_attachment
from tests.helpers.robot import RobotRun, robot_keys

pytestmark = pytest.mark.integration


def _foxglove(typename: str):
    schema = Schema(id=1, name=typename, encoding="ros2msg", data=ros2.msgdef(typename).encode())
    return DecoderFactory().decoder_for("cdr", schema)


def _decode_every_sample_twice(run: RobotRun) -> dict[str, int]:
    """Every sample on the robot's keys through rosbags and through Foxglove's mcap-ros2-support:
    both must read it, and read the same values. The count per type."""
    counts = {}
    for typename, key in robot_keys(run.mode).items():
        fox = _foxglove(typename)
        samples = run.captured.of(key)
        for _, payload, _, _ in samples:
            ours, theirs = ros2.deserialize(payload, typename), fox(payload)
            if typename == SCAN:
                assert np.array_equal(np.asarray(ours.ranges), np.asarray(theirs.ranges, dtype=np.float32))
                assert (ours.angle_min, ours.angle_increment, ours.range_max) == pytest.approx(
                    (theirs.angle_min, theirs.angle_increment, theirs.range_max))
                assert ours.header.frame_id == theirs.header.frame_id == "base_laser"
            elif typename == ODOM:
                assert ours.pose.pose.position.x == theirs.pose.pose.position.x
                assert ours.pose.pose.orientation.z == theirs.pose.pose.orientation.z
                assert ours.child_frame_id == theirs.child_frame_id == "base_link"
            else:
                assert (ours.linear.x, ours.angular.z) == (theirs.linear.x, theirs.angular.z)
        counts[typename] = len(samples)
    return counts


def _rmw_attachments_are_rmw_zenohs(run: RobotRun) -> None:
    for key in robot_keys("rmw").values():
        last: dict[bytes, int] = {}
        for _, _, att, _ in run.captured.of(key):
            seq, stamp_ns, gid = parse_attachment(att)  # 33 bytes: int64 seq, int64 ns, 0x10, GID
            assert seq > last.get(gid, 0) and stamp_ns > 1_600_000_000 * 10**9
            last[gid] = seq


@pytest.mark.parametrize("mode", ["bridge", "rmw"])
def test_the_whole_system_explores_then_reaches_five_targets_through_a_fake_ros2_robot(tmp_path, mode):
    t0 = time.monotonic()
    with RobotRun(tmp_path, mode) as run:
        result = run.result()
        wall = time.monotonic() - t0
        counts = _decode_every_sample_twice(run)
        if mode == "rmw":
            _rmw_attachments_are_rmw_zenohs(run)
            tokens = run.captured.tokens
            assert any("/NN/%/%/semaforr_robot" in t for t in tokens)
            assert any("/MP/%/%/semaforr_robot/%cmd_vel/geometry_msgs::msg::dds_::Twist_/RIHS01_" in t for t in tokens)
            assert any("/MS/%/%/semaforr_robot/%scan/sensor_msgs::msg::dds_::LaserScan_/RIHS01_" in t for t in tokens)
            assert any("/MP/%/%/fake_robot/%odom/nav_msgs::msg::dds_::Odometry_/RIHS01_" in t for t in tokens)
        twists = [ros2.deserialize(p, TWIST) for _, p, _, _ in run.captured.of(robot_keys(mode)[TWIST])]
    print(f"{mode}: {result['targets_reached']}/5 in {wall:.1f} s wall, samples {counts}")
    assert result["targets_total"] == 5 and result["targets_reached"] >= 4
    assert result["exploration_time_s"] > 5 and result["skeleton"]["vertices"] >= 2
    assert counts[SCAN] > 15 * 20 and counts[ODOM] > 15 * 20  # 15 Hz through a run of more than 20 s
    moving = [t for t in twists if t.linear.x or t.angular.z]
    assert moving and max(t.linear.x for t in twists) <= 3.0 and min(t.linear.x for t in twists) >= 0.0
    assert max(abs(t.angular.z) for t in twists) <= 4.0


def reasons_of(output: str) -> list[str]:
    return [line for line in output.splitlines() if line.startswith("semaforr explorer: error:")]


def test_with_noisy_ranges_and_drifting_odometry_the_robot_still_reaches_most_targets(tmp_path):
    # range noise, dropouts and a drifting odometry (tests.helpers.robot.NOISE, DRIFT); a target not
    # reached in 50 actions is given up, so a lost one costs seconds, not minutes (the reached ones
    # take 2 to 12 actions each)
    with RobotRun(tmp_path, "rmw", seed=2, noise=True, sets=["navigation.actions_per_target=50"]) as run:
        result = run.result(timeout_s=420)
    print(f"noise, seed 2: {result['targets_reached']}/5, {result['travel_time_s']:.1f} s")
    # the run is real time, so it does not repeat: eight runs of seeds 2-4 under this noise and
    # more reached 39 of 40 targets, none fewer than 4 of 5 (README, "Drive a ROS 2 robot"); what
    # must hold is that the task goes to its end, every target reached or given up in its budget,
    # and that the robot reaches most of them
    assert result["targets_total"] == 5 and result["targets_reached"] >= 3
    assert all(t["reached"] or t["actions"] <= 50 for t in result["per_target"])


def test_killing_the_robots_publisher_stops_the_motion_within_half_a_second_and_the_run_ends_in_one_line(tmp_path):
    run = RobotRun(tmp_path, "bridge", minutes=2.0, sets=["bus.rejoin_timeout_s=2", "robot.stale_wait_s=2"])
    try:
        run.start()
        cmd = robot_keys("bridge")[TWIST]
        deadline = time.monotonic() + 60
        moving = lambda: [s for s in run.captured.of(cmd) if struct.unpack_from("<d", s[1], 4)[0] > 0]  # noqa: E731
        while len(moving()) < 20 and time.monotonic() < deadline:  # exploring, and driving forward
            time.sleep(0.02)
        assert moving(), "the robot never moved"
        run.fake.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        explorer, arbiter = run.system.wait("explorer", 30), run.system.wait("arbiter", 30)
        last_motion = max(s[3] for s in run.captured.of(cmd) if struct.unpack_from("<d", s[1], 4)[0] != 0
                          or struct.unpack_from("<d", s[1], 4 + 40)[0] != 0)
        after = [s for s in run.captured.of(cmd) if s[3] > killed + 0.5]
        out_explorer, out_arbiter = run.system.stop("explorer"), run.system.stop("arbiter")
    finally:
        run.close()
    print(f"kill: last motion commanded {last_motion - killed:+.3f} s after the kill; {reasons_of(out_explorer)}")
    assert last_motion - killed < 0.5, f"motion commanded {last_motion - killed:.2f} s after the kill"
    assert after and all(ros2.deserialize(s[1], TWIST).linear.x == 0.0 for s in after)  # zeros go on
    assert explorer == 3 and arbiter == 3
    reasons = reasons_of(out_explorer)
    assert len(reasons) == 1 and "from the robot" in reasons[0] and "Traceback" not in out_explorer, out_explorer
    assert any(line.startswith("semaforr arbiter: error:") for line in out_arbiter.splitlines()), out_arbiter
