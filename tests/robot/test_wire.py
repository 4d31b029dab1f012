"""The two ways a ROS 2 robot's topics look on Zenoh, checked against rmw_zenoh's own bytes."""

import pytest

from services.robot.wire import (ATTACHMENT_BYTES, SCAN, TWIST, Wire, WireError, attachment, dds_type_name,
                                 parse_attachment)

# rmw_zenoh_cpp 0.2.13 (Jazzy): the talker demo's /chatter publisher token and one sample's attachment
TALKER = ("@ros2_lv/87/78cf7f7f723020cd89f943acf3eb2710/0/11/MP/%/%/talker/%chatter/std_msgs::msg::dds_::String_/"
          "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18/::,7:,:,:,,")
CHATTER_ATTACHMENT = bytes.fromhex("0300000000000000dca5f02d39ace8181031b1bb10e2fda68e3b7018e216540748")


def test_a_bridged_scan_is_the_key_scan_under_the_robots_namespace():
    assert Wire("bridge").key("scan", SCAN) == "scan"
    assert Wire("bridge", namespace="/robot1").key("scan", SCAN) == "robot1/scan"
    assert Wire("bridge").key("/cmd_vel", TWIST) == "cmd_vel"


def test_an_rmw_zenoh_key_holds_the_domain_the_dds_type_name_and_the_rihs01_hash():
    assert Wire("rmw", domain=7).key("cmd_vel", TWIST) == (
        "7/cmd_vel/geometry_msgs::msg::dds_::Twist_/"
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a")
    assert Wire("rmw", namespace="robot1").key("scan", SCAN).startswith("0/robot1/scan/sensor_msgs::msg::dds_::")
    assert dds_type_name("nav_msgs/msg/Odometry") == "nav_msgs::msg::dds_::Odometry_"


def test_a_publisher_token_is_written_as_rmw_zenoh_writes_it():
    zid = "78cf7f7f723020cd89f943acf3eb2710"
    assert Wire("rmw", domain=87).entity_token(zid, 0, 11, "MP", "talker", "/chatter", "std_msgs/msg/String",
                                               qos="::,7:,:,:,,") == TALKER
    assert Wire("rmw").node_token(zid, 0, "semaforr_robot") == f"@ros2_lv/0/{zid}/0/0/NN/%/%/semaforr_robot"


def test_the_attachment_is_rmw_zenohs_33_bytes():
    seq, stamp_ns, gid = parse_attachment(CHATTER_ATTACHMENT)
    assert seq == 3 and stamp_ns > 1_700_000_000 * 10**9 and gid.hex() == "31b1bb10e2fda68e3b7018e216540748"
    assert attachment(seq, stamp_ns, gid) == CHATTER_ATTACHMENT
    assert len(CHATTER_ATTACHMENT) == ATTACHMENT_BYTES


@pytest.mark.parametrize("raw", [None, b"", CHATTER_ATTACHMENT[:-1], CHATTER_ATTACHMENT[:16] + b"\x0f" + bytes(16)])
def test_a_sample_without_rmw_zenohs_attachment_is_refused(raw):
    with pytest.raises(WireError):
        parse_attachment(raw)


def test_an_unknown_key_mode_or_domain_is_refused():
    with pytest.raises(ValueError, match="--ros2 'dds'"):
        Wire("dds")
    with pytest.raises(ValueError, match="--domain 300"):
        Wire("rmw", domain=300)
