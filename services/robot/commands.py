"""`semaforr robot`: a ROS 2 robot (or Gazebo) in the simulator's place, over Zenoh."""

from __future__ import annotations

import os

from services import console


def cmd_robot(args) -> int:
    from shared.logging import Recording

    from .node import RobotNode
    from .wire import Wire

    cfg = console.config_of(args)
    console.bus_flags(cfg, args, serve=True)
    try:
        wire = Wire(args.ros2, args.namespace, args.domain)
    except ValueError as exc:
        console.error("robot", exc)
        return 2
    rec = Recording(args.run, rrd_path=args.rrd or cfg.log.rrd, connect_url=args.rerun_connect or cfg.log.connect)
    node = RobotNode(cfg, args.world, args.run, wire, pose_source=args.pose,
                     topics={"scan": args.scan_topic, "odom": args.odom_topic, "tf": args.tf_topic,
                             "cmd_vel": args.cmd_vel_topic},
                     map_frame=args.map_frame, base_frame=args.base_frame, recording=rec)
    return console.serve(node, f"robot ready: run {args.run}, {args.ros2} keys, world {node.world.name}",
                         args.run if args.until_result else "")


def add_commands(c) -> None:
    from worlds import DEFAULT_WORLD

    env = os.environ.get
    r = c.service("robot", cmd_robot, "drive a ROS 2 robot in the simulator's place (sim/* keys; /scan, /odom "
                  "or /tf in, /cmd_vel out)", until_result=True)
    r.add_argument("--world", default=env("SEMAFORR_WORLD", DEFAULT_WORLD),
                   help="the world the robot is in: its name and footprint for sim/info, its start pose for "
                        "where the odometry frame lies (built-in name or world file; env SEMAFORR_WORLD)")
    r.add_argument("--ros2", choices=["bridge", "rmw"], default=env("SEMAFORR_ROS2", "bridge"),
                   help="key mode: bridge (zenoh-bridge-ros2dds: /scan -> scan) or rmw (rmw_zenoh, ROS 2 Jazzy: "
                        "<domain>/scan/<type>/<hash>, attachments, liveliness tokens)")
    r.add_argument("--namespace", default="", help="the robot's ROS namespace (bridge: the key prefix)")
    r.add_argument("--domain", type=int, default=int(env("ROS_DOMAIN_ID", "0")),
                   help="ROS domain id, rmw mode (env ROS_DOMAIN_ID)")
    r.add_argument("--pose", choices=["odom", "tf"], default="odom",
                   help="odom: nav_msgs/Odometry, laid on the world at the start pose; tf: map -> base_link from "
                        "/tf (a localiser runs)")
    r.add_argument("--scan-topic", default="scan")
    r.add_argument("--odom-topic", default="odom")
    r.add_argument("--tf-topic", default="tf")
    r.add_argument("--cmd-vel-topic", default="cmd_vel")
    r.add_argument("--map-frame", default="map")
    r.add_argument("--base-frame", default="base_link")
