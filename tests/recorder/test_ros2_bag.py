"""A recording as a ROS 2 bag, read back by Foxglove's own decoder (`mcap-ros2-support`): a
second, independent implementation of ROS 2 CDR and message definitions."""

import math

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from services.recorder.ros2 import TOPICS, passage_cells
from services.recorder.to_ros2 import bag_to_ros2
from tests.helpers.recordings import explored_recording


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    rec = explored_recording("corridor", minutes=1.0)
    out = tmp_path_factory.mktemp("ros2") / "run-ros2.mcap"
    counts = bag_to_ros2(rec.samples, str(out), rec.config)
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        profile = reader.get_header().profile
        messages = [(c.topic, s, m, d) for s, c, m, d in reader.iter_decoded_messages()]
    return rec, counts, profile, messages, out


def _of(messages, topic):
    return [(m, d) for t, _, m, d in messages if t == topic]


def test_every_message_of_every_topic_decodes_with_foxglove_decoder(bag):
    rec, counts, profile, messages, _ = bag
    assert profile == "ros2"
    assert counts["malformed"] == 0
    assert {t for t, *_ in messages} == set(TOPICS)
    assert {t: len(_of(messages, t)) for t in TOPICS} == {t: counts[t] for t in TOPICS}
    assert {s.encoding for _, s, _, _ in messages} == {"ros2msg"}


def test_each_view_is_a_laser_scan_in_the_laser_frame_with_its_ranges_and_angles(bag):
    rec, _, _, messages, _ = bag
    scans = _of(messages, "/scan")
    assert len(scans) == len(rec.views)
    for (m, d), v in zip(scans, rec.views):
        assert d.header.frame_id == "base_laser"
        assert len(d.ranges) == 660
        assert np.array_equal(np.asarray(d.ranges, np.float32), v.ranges_array())
        assert d.angle_min == pytest.approx(v.angle_min, abs=1e-6)
        assert d.angle_increment == pytest.approx(v.angle_increment, abs=1e-9)
        assert d.range_max == pytest.approx(v.range_max)
        # stamps and log times are simulated time
        assert d.header.stamp.sec + d.header.stamp.nanosec * 1e-9 == pytest.approx(v.sim_time_s, abs=1e-9)
        assert m.log_time == round(v.sim_time_s * 1e9)


def test_tf_chains_map_odom_base_link_and_odometry_holds_each_pose(bag):
    rec, _, _, messages, _ = bag
    for (_, tf), (_, odom), v in zip(_of(messages, "/tf"), _of(messages, "/odom"), rec.views):
        chain = [(t.header.frame_id, t.child_frame_id) for t in tf.transforms]
        assert chain == [("map", "odom"), ("odom", "base_link"), ("base_link", "base_laser")]
        base = tf.transforms[1].transform
        q = base.rotation
        assert (base.translation.x, base.translation.y) == pytest.approx((v.pose.x, v.pose.y))
        assert 2 * math.atan2(q.z, q.w) == pytest.approx(math.atan2(math.sin(v.pose.theta), math.cos(v.pose.theta)))
        p = odom.pose.pose
        assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
        assert (p.position.x, p.position.y) == pytest.approx((v.pose.x, v.pose.y))


def test_the_sensed_map_is_an_occupancy_grid_over_the_world_at_its_resolution(bag):
    rec, _, _, messages, _ = bag
    maps = [d for _, d in _of(messages, "/map")]
    x0, y0, x1, y1 = rec.world.bounds
    for d in maps:
        assert d.header.frame_id == "map"
        assert d.info.resolution == pytest.approx(0.1)
        assert (d.info.origin.position.x, d.info.origin.position.y) == pytest.approx((x0, y0))
        assert d.info.width == math.ceil((x1 - x0) / 0.1 - 1e-9) and len(d.data) == d.info.width * d.info.height
    known = [int((np.asarray(d.data) >= 0).sum()) for d in maps]
    assert known == sorted(known) and known[-1] > known[0]  # it grows as the robot sees more
    cells = np.asarray(maps[-1].data).reshape(maps[-1].info.height, maps[-1].info.width)
    v = rec.views[-1]
    row, col = int((v.pose.y - y0) / 0.1), int((v.pose.x - x0) / 0.1)
    assert cells[row, col] == 0  # where the robot stands is free


def test_the_passage_grid_is_the_one_the_live_explorer_built(bag):
    rec, counts, _, messages, _ = bag
    assert counts["followed_skeleton_matches"]
    last = _of(messages, "/passages")[-1][1]
    g = rec.explorer.grid
    assert (last.info.width, last.info.height) == (g.nx, g.ny)
    assert np.array_equal(np.asarray(last.data).reshape(g.ny, g.nx), passage_cells(g.labels))
    assert (np.asarray(last.data) == 100).any() and ((np.asarray(last.data) > 0) & (np.asarray(last.data) < 100)).any()


def test_skeleton_plan_goal_and_decisions_carry_what_the_run_said(bag):
    rec, _, _, messages, _ = bag
    final = _of(messages, "/skeleton")[-1][1]
    regions = [m for m in final.markers if m.ns == "regions"]
    edges = [m for m in final.markers if m.ns == "edges"][0]
    assert final.markers[0].action == 3  # DELETEALL: an older version's regions do not linger
    assert len(regions) == len(rec.explorer.skeleton.regions)
    assert len(edges.points) == 2 * len(rec.explorer.skeleton.edges)
    path = _of(messages, "/plan")[0][1]
    assert len(path.poses) == 3 and path.header.frame_id == "map"
    goal = _of(messages, "/goal")[0][1]
    assert (goal.pose.position.x, goal.pose.position.y) == pytest.approx((rec.world.start.x, rec.world.start.y))
    status = _of(messages, "/decisions")[0][1].status[0]
    assert (status.name, status.message) == ("Greedy", "votes 4.5")
    assert {kv.key: kv.value for kv in status.values}["tier"] == "3"


def test_the_single_file_opens_as_a_rosbag2_bag_with_every_topic_and_type(bag):
    from rosbags.rosbag2 import Reader

    _, counts, _, _, path = bag
    with Reader(path) as reader:  # rosbags' rosbag2 reader: profile, schemas, channel metadata as rosbag2 has them
        found = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
    assert found == {t: (TOPICS[t], counts[t]) for t in TOPICS}
