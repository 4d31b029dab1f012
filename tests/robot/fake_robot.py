"""A fake ROS 2 robot for the tests: a kinematic unicycle in one of our worlds, speaking ROS 2 over
Zenoh in either key mode (`services.robot.wire`), as its own OS process:

    python -m tests.robot.fake_robot --connect tcp/127.0.0.1:PORT --mode bridge|rmw [--seed S] ...

It integrates the latest /cmd_vel (geometry_msgs/Twist, CDR) at `--physics-hz`, stops a forward
move at contact with a wall (the simulator's sweep; it never passes through one), and drops to
zero velocity when no command came for `--cmd-timeout` s, as real bases do. At `--rate` Hz it
publishes /scan (sensor_msgs/LaserScan from our laser at the true pose, with the config's seeded
laser faults) and /odom (nav_msgs/Odometry, starting at 0, 0, 0 as a robot's odometry does, and
drifting: a wheel-scale error drawn once and heading noise per step, seeded), both stamped with
the wall clock; with `--tf` also /tf (map -> odom, the correction a localiser would publish, and
odom -> base_link). In rmw mode every sample carries rmw_zenoh's attachment and the node holds
its liveliness tokens. Time is real: this robot runs at the speed of the clock.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import threading
import time

import numpy as np
import zenoh

from services.recorder import ros2
from services.robot.core import compose, inverse
from services.robot.wire import ODOM, SCAN, TF, TWIST, Wire, attachment, parse_attachment
from services.simulator.core import Simulator
from shared.config import load_config
from shared.geometry import wrap_angle
from shared.messages import Pose
from worlds import load_world


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="fake_robot")
    p.add_argument("--connect", required=True)
    p.add_argument("--world", default="small-office")
    p.add_argument("--mode", choices=["bridge", "rmw"], default="bridge")
    p.add_argument("--namespace", default="")
    p.add_argument("--domain", type=int, default=0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rate", type=float, default=15.0, help="scan and odometry rate, Hz")
    p.add_argument("--physics-hz", type=float, default=100.0)
    p.add_argument("--cmd-timeout", type=float, default=0.5, help="s without /cmd_vel before the base stops")
    p.add_argument("--odom-scale-error", type=float, default=0.0, help="std of the wheel-scale error (fraction)")
    p.add_argument("--odom-heading-noise", type=float, default=0.0, help="rad of heading noise per sqrt(m + rad)")
    p.add_argument("--tf", action="store_true", help="also publish /tf: map -> odom -> base_link")
    p.add_argument("--set", action="append", default=[], help="config overrides (the laser and its faults)")
    args = p.parse_args(argv)

    cfg = load_config(overrides=args.set)
    world = load_world(args.world, cfg.robot.radius_m, cfg.sim.start)
    sim = Simulator(world, cfg)
    # the true pose: the world's start, heading and all, where `semaforr robot` lays its odometry (a
    # robot stands where it was put: the simulator's seeded start heading is not a robot's); the
    # seed sets the laser faults (sim.rng) and the odometry's drift
    w = world.start
    sim.reset("fake", Pose(w.x, w.y, w.theta), args.seed)
    rng = np.random.default_rng(args.seed + 1000)
    scale = 1.0 + args.odom_scale_error * float(rng.standard_normal())
    wire = Wire(args.mode, args.namespace, args.domain)

    zc = zenoh.Config()
    zc.insert_json5("mode", '"peer"')
    zc.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
    zc.insert_json5("connect/endpoints", json.dumps([args.connect]))
    zc.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(zc)
    gid = {t: os.urandom(16) for t in ("scan", "odom", "tf")}
    seq = {t: 0 for t in gid}
    pubs = {"scan": session.declare_publisher(wire.key("scan", SCAN)),
            "odom": session.declare_publisher(wire.key("odom", ODOM))}
    if args.tf:
        pubs["tf"] = session.declare_publisher(wire.key("tf", TF))
    tokens = []
    if args.mode == "rmw":
        zid = str(session.zid())
        tokens = [session.liveliness().declare_token(t) for t in (
            wire.node_token(zid, 0, "fake_robot"),
            wire.entity_token(zid, 0, 1, "MP", "fake_robot", "scan", SCAN),
            wire.entity_token(zid, 0, 2, "MP", "fake_robot", "odom", ODOM),
            wire.entity_token(zid, 0, 3, "MS", "fake_robot", "cmd_vel", TWIST))]

    lock = threading.Lock()
    cmd = {"v": 0.0, "w": 0.0, "at": -math.inf}

    def on_cmd(sample: zenoh.Sample) -> None:
        try:
            if args.mode == "rmw":
                att = sample.attachment
                parse_attachment(None if att is None else att.to_bytes())
            t = ros2.deserialize(sample.payload.to_bytes(), TWIST)
        except Exception as exc:  # a robot ignores what it cannot read
            print(f"fake robot: dropped a command: {exc}", flush=True)
            return
        with lock:
            cmd.update(v=float(t.linear.x), w=float(t.angular.z), at=time.monotonic())

    sub = session.declare_subscriber(wire.key("cmd_vel", TWIST), on_cmd)

    def put(topic: str, msg, typename: str) -> None:
        data = ros2.serialize(msg, typename)
        if args.mode == "rmw":
            seq[topic] += 1
            pubs[topic].put(data, attachment=attachment(seq[topic], time.time_ns(), gid[topic]))
        else:
            pubs[topic].put(data)

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    odom = (0.0, 0.0, 0.0)
    x, y, th = sim.pose.x, sim.pose.y, sim.pose.theta
    tick, period = 1.0 / args.physics_hz, 1.0 / args.rate
    last = time.monotonic()
    next_pub = last
    print(f"fake robot ready: {args.mode} keys, scan on {wire.key('scan', SCAN)}", flush=True)
    while not stop.is_set():
        now = time.monotonic()
        dt, last = now - last, now
        with lock:
            v, w = (cmd["v"], cmd["w"]) if now - cmd["at"] <= args.cmd_timeout else (0.0, 0.0)
        moved = 0.0
        if v > 0:
            moved, _ = sim.sweep(x, y, th, v * dt)
            x, y = x + moved * math.cos(th), y + moved * math.sin(th)
        turned = w * dt
        th = wrap_angle(th + turned)
        if moved or turned:  # the wheels' account of it
            noise = args.odom_heading_noise * math.sqrt(abs(moved) + abs(turned)) * float(rng.standard_normal())
            ox, oy, oth = odom
            odom = (ox + scale * moved * math.cos(oth), oy + scale * moved * math.sin(oth),
                    wrap_angle(oth + turned + noise))
        if now >= next_pub:
            next_pub = max(next_pub + period, now)
            stamp = time.time()
            sim.pose = Pose(x, y, th)
            las = sim.laser
            put("scan", ros2.laser_scan(stamp, ros2.LASER, las.angle_min, las.angle_increment, las.range_min,
                                        las.range_max, sim.scan(), period), SCAN)
            put("odom", ros2.odometry(stamp, *odom, v, w), ODOM)
            if args.tf:
                fix = compose((x, y, th), inverse(odom))  # map <- odom: what a localiser would say
                put("tf", ros2.typestore().types[TF](transforms=[
                    ros2._transform(stamp, ros2.MAP, ros2.ODOM, *fix),
                    ros2._transform(stamp, ros2.ODOM, ros2.BASE, *odom)]), TF)
        stop.wait(max(0.0, tick - (time.monotonic() - now)))
    sub.undeclare()
    for t in tokens:
        t.undeclare()
    session.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
