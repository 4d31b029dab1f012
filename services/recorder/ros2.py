"""Our messages as standard ROS 2 messages (REP-103 units, REP-105 frames), and a ROS 2 bag.

The builders are pure: each takes our message (`shared.messages`) or a grid and returns a ROS 2
message object of `rosbags`' type store (Humble's definitions; these types are the same in
Jazzy and Kilted). `Ros2BagWriter` writes them as rosbag2 does in MCAP storage: profile `ros2`,
one `ros2msg` schema per type (the full message definition, dependencies included), `cdr`
payloads with their 4-byte encapsulation header, so Foxglove, `ros2 bag` and `mcap-ros2-support`
read every topic.

| topic        | type                                 | frame       | what                                     |
|--------------|--------------------------------------|-------------|------------------------------------------|
| `/tf`        | tf2_msgs/msg/TFMessage               | map         | map -> odom (identity: localization is exact), odom -> base_link (the pose), base_link -> base_laser |
| `/scan`      | sensor_msgs/msg/LaserScan            | base_laser  | every view: angle_min, increment, ranges as the simulator sent them |
| `/odom`      | nav_msgs/msg/Odometry                | odom        | every view: pose, and the velocity of the action that led to it |
| `/map`       | nav_msgs/msg/OccupancyGrid           | map         | the robot's sensed map (0 free, 100 hit, -1 unknown), as it grows |
| `/passages`  | nav_msgs/msg/OccupancyGrid           | map         | the passage grid: -1 unlabelled, 100 obstructed, 1..99 passage number (mod 99) |
| `/skeleton`  | visualization_msgs/msg/MarkerArray   | map         | each skeleton version: regions (cylinders), edges (one line list) |
| `/plan`      | nav_msgs/msg/Path                    | map         | each target's plan: its waypoints         |
| `/goal`      | geometry_msgs/msg/PoseStamped        | map         | each target                               |
| `/decisions` | diagnostic_msgs/msg/DiagnosticArray  | base_link   | each decision: name = advisor, message = reason, values tier, action, step, target |

Stamps are simulated time (the view's `sim_time_s`), and so is each message's log time.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shared.messages import DecisionRecord, PlanRecord, SkeletonUpdate, View

MAP, ODOM, BASE, LASER = "map", "odom", "base_link", "base_laser"

TOPICS = {
    "/tf": "tf2_msgs/msg/TFMessage",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/odom": "nav_msgs/msg/Odometry",
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/passages": "nav_msgs/msg/OccupancyGrid",
    "/skeleton": "visualization_msgs/msg/MarkerArray",
    "/plan": "nav_msgs/msg/Path",
    "/goal": "geometry_msgs/msg/PoseStamped",
    "/decisions": "diagnostic_msgs/msg/DiagnosticArray",
}

_STORE = None


def typestore():
    """Humble's type store (loaded once)."""
    global _STORE
    if _STORE is None:
        from rosbags.typesys import Stores, get_typestore

        _STORE = get_typestore(Stores.ROS2_HUMBLE)
    return _STORE


def _t(name: str):
    return typestore().types[name]


def stamp(sim_time_s: float):
    ns = int(round(sim_time_s * 1e9))
    return _t("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def header(sim_time_s: float, frame: str):
    return _t("std_msgs/msg/Header")(stamp=stamp(sim_time_s), frame_id=frame)


def _quaternion(yaw: float):
    return _t("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def _pose(x: float, y: float, yaw: float = 0.0):
    return _t("geometry_msgs/msg/Pose")(position=_t("geometry_msgs/msg/Point")(x=float(x), y=float(y), z=0.0),
                                         orientation=_quaternion(yaw))


def _transform(t: float, parent: str, child: str, x: float, y: float, yaw: float):
    tf = _t("geometry_msgs/msg/Transform")(translation=_t("geometry_msgs/msg/Vector3")(x=float(x), y=float(y), z=0.0),
                                           rotation=_quaternion(yaw))
    return _t("geometry_msgs/msg/TransformStamped")(header=header(t, parent), child_frame_id=child, transform=tf)


def tf_of(view: View):
    """REP-105: map -> odom (identity), odom -> base_link (the pose), base_link -> base_laser (the
    laser sits at the body's centre)."""
    p, t = view.pose, view.sim_time_s
    return _t("tf2_msgs/msg/TFMessage")(transforms=[_transform(t, MAP, ODOM, 0.0, 0.0, 0.0),
                                                    _transform(t, ODOM, BASE, p.x, p.y, p.theta),
                                                    _transform(t, BASE, LASER, 0.0, 0.0, 0.0)])


def scan_of(view: View, scan_time_s: float = 1 / 15):
    return laser_scan(view.sim_time_s, LASER, view.angle_min, view.angle_increment, view.range_min, view.range_max,
                      view.ranges_array(), scan_time_s)


def laser_scan(stamp_s: float, frame: str, angle_min: float, angle_increment: float, range_min: float,
               range_max: float, ranges: np.ndarray, scan_time_s: float = 1 / 15):
    """A sensor_msgs/LaserScan: beam i at angle_min + i * angle_increment (radians, counter-clockwise)."""
    ranges = np.asarray(ranges, dtype=np.float32)
    return _t("sensor_msgs/msg/LaserScan")(
        header=header(stamp_s, frame), angle_min=float(angle_min),
        angle_max=float(angle_min + (ranges.size - 1) * angle_increment), angle_increment=float(angle_increment),
        time_increment=0.0, scan_time=float(scan_time_s), range_min=float(range_min), range_max=float(range_max),
        ranges=ranges, intensities=np.zeros(0, np.float32))


def odometry_of(view: View, previous: View | None):
    """The pose, and the mean velocity since the previous view (in the body frame, REP-103)."""
    p = view.pose
    vx = wz = 0.0
    if previous is not None and view.sim_time_s > previous.sim_time_s:
        dt = view.sim_time_s - previous.sim_time_s
        q = previous.pose
        vx = (math.cos(q.theta) * (p.x - q.x) + math.sin(q.theta) * (p.y - q.y)) / dt
        wz = math.atan2(math.sin(p.theta - q.theta), math.cos(p.theta - q.theta)) / dt
    return odometry(view.sim_time_s, p.x, p.y, p.theta, vx, wz)


def twist(vx: float, wz: float):
    """A geometry_msgs/Twist in the body frame (REP-103): vx forward, m/s; wz counter-clockwise, rad/s."""
    V3 = _t("geometry_msgs/msg/Vector3")
    return _t("geometry_msgs/msg/Twist")(linear=V3(x=float(vx), y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=float(wz)))


def odometry(stamp_s: float, x: float, y: float, yaw: float, vx: float = 0.0, wz: float = 0.0,
             frame: str = ODOM, child: str = BASE):
    zero = np.zeros(36, np.float64)
    return _t("nav_msgs/msg/Odometry")(
        header=header(stamp_s, frame), child_frame_id=child,
        pose=_t("geometry_msgs/msg/PoseWithCovariance")(pose=_pose(x, y, yaw), covariance=zero),
        twist=_t("geometry_msgs/msg/TwistWithCovariance")(twist=twist(vx, wz), covariance=zero))


def yaw_of(q) -> float:
    """The heading of a geometry_msgs/Quaternion (rotation about z, radians)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def seconds(stamp) -> float:
    """A builtin_interfaces/Time as seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def serialize(msg, typename: str) -> bytes:
    """CDR bytes with their 4-byte encapsulation header, as rmw and zenoh-bridge-ros2dds carry them."""
    return bytes(typestore().serialize_cdr(msg, typename))


def deserialize(data: bytes, typename: str):
    return typestore().deserialize_cdr(data, typename)


def msgdef(typename: str) -> str:
    """The full ros2msg definition (dependencies included), as rosbag2 and Foxglove read it."""
    return typestore().generate_msgdef(typename, ros_version=2)[0]


def type_hash(typename: str) -> str:
    """The type's RIHS01 hash (REP-2011), as rmw_zenoh puts it in its keys."""
    return typestore().hash_rihs01(typename)


def occupancy_grid(sim_time_s: float, cells: np.ndarray, origin: tuple[float, float], resolution_m: float):
    """`cells` (rows = y from the origin up, columns = x), int8 values 0..100 or -1: row-major from
    the cell at `origin`, as nav_msgs/OccupancyGrid lays it out."""
    cells = np.ascontiguousarray(cells, dtype=np.int8)
    h, w = cells.shape
    info = _t("nav_msgs/msg/MapMetaData")(map_load_time=stamp(sim_time_s), resolution=float(resolution_m),
                                           width=int(w), height=int(h), origin=_pose(origin[0], origin[1]))
    return _t("nav_msgs/msg/OccupancyGrid")(header=header(sim_time_s, MAP), info=info, data=cells.ravel())


def sensed_cells(hit: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """The sensed map's cells as occupancy: 100 where a beam ended, 0 where one crossed, -1 elsewhere."""
    out = np.full(hit.shape, -1, np.int8)
    out[seen] = 0
    out[hit] = 100
    return out


def passage_cells(labels: np.ndarray) -> np.ndarray:
    """The passage grid's labels ([i, j] = [x, y]: 0 unlabelled, -1 obstructed, k passage k) as
    occupancy rows: -1 unlabelled, 100 obstructed, 1..99 the passage number (mod 99)."""
    lab = np.asarray(labels).T
    out = np.full(lab.shape, -1, np.int8)
    out[lab < 0] = 100
    k = lab > 0
    out[k] = ((lab[k] - 1) % 99 + 1).astype(np.int8)
    return out


def _colour(r: float, g: float, b: float, a: float):
    return _t("std_msgs/msg/ColorRGBA")(r=r, g=g, b=b, a=a)


def _marker(t: float, ns: str, ident: int, kind: int, action: int = 0, pose=None, scale=(1.0, 1.0, 1.0),
            colour=(1.0, 1.0, 1.0, 1.0), points=()):
    M = _t("visualization_msgs/msg/Marker")
    P = _t("geometry_msgs/msg/Point")
    return M(header=header(t, MAP), ns=ns, id=ident, type=kind, action=action, pose=pose or _pose(0.0, 0.0),
             scale=_t("geometry_msgs/msg/Vector3")(x=scale[0], y=scale[1], z=scale[2]), color=_colour(*colour),
             lifetime=_t("builtin_interfaces/msg/Duration")(sec=0, nanosec=0), frame_locked=False,
             points=[P(x=float(x), y=float(y), z=0.0) for x, y in points], colors=[], texture_resource="",
             texture=_t("sensor_msgs/msg/CompressedImage")(header=header(t, ""), format="", data=np.zeros(0, np.uint8)),
             uv_coordinates=[], text="", mesh_resource="",
             mesh_file=_t("visualization_msgs/msg/MeshFile")(filename="", data=np.zeros(0, np.uint8)),
             mesh_use_embedded_materials=False)


def skeleton_markers(m: SkeletonUpdate):
    """A skeleton version: every marker before it deleted, each region a flat cylinder as wide as
    the region, the edges one line list through their endpoints."""
    M = _t("visualization_msgs/msg/Marker")
    t = m.sim_time_s
    markers = [_marker(t, "", 0, M.CUBE, action=M.DELETEALL)]
    for i, r in enumerate(m.regions):
        markers.append(_marker(t, "regions", i, M.CYLINDER, pose=_pose(r.x, r.y),
                               scale=(2 * r.radius, 2 * r.radius, 0.02), colour=(0.1, 0.6, 0.25, 0.25)))
    pts = [p for e in m.edges for p in ((e.ax, e.ay), (e.bx, e.by))]
    markers.append(_marker(t, "edges", 0, M.LINE_LIST, scale=(0.06, 0.0, 0.0), colour=(0.9, 0.45, 0.0, 1.0),
                           points=pts))
    return _t("visualization_msgs/msg/MarkerArray")(markers=markers)


def path_of(rec: PlanRecord, sim_time_s: float):
    PS = _t("geometry_msgs/msg/PoseStamped")
    poses = [PS(header=header(sim_time_s, MAP), pose=_pose(w.x, w.y)) for w in rec.reply.waypoints]
    return _t("nav_msgs/msg/Path")(header=header(sim_time_s, MAP), poses=poses)


def goal_of(rec: PlanRecord, sim_time_s: float):
    return _t("geometry_msgs/msg/PoseStamped")(header=header(sim_time_s, MAP),
                                               pose=_pose(rec.request.target.x, rec.request.target.y))


def decision_of(d: DecisionRecord, sim_time_s: float):
    KV = _t("diagnostic_msgs/msg/KeyValue")
    S = _t("diagnostic_msgs/msg/DiagnosticStatus")
    values = [KV(key="tier", value=str(d.tier)), KV(key="advisor", value=d.advisor),
              KV(key="action", value=str(d.action)), KV(key="step", value=str(d.step)),
              KV(key="target", value=str(d.target_index))]
    status = S(level=S.OK, name=d.advisor, message=d.reason, hardware_id="arbiter", values=values)
    return _t("diagnostic_msgs/msg/DiagnosticArray")(header=header(sim_time_s, BASE), status=[status])


class Ros2BagWriter:
    """A ROS 2 bag in one MCAP file (rosbag2's MCAP storage layout); `close()` writes the footer."""

    def __init__(self, path: str | Path):
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="semaforr")
        self._channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}

    def _channel(self, topic: str) -> int:
        ch = self._channels.get(topic)
        if ch is None:
            typename = TOPICS[topic]
            text, _ = typestore().generate_msgdef(typename, ros_version=2)
            schema = self._writer.register_schema(typename, "ros2msg", text.encode())
            ch = self._writer.register_channel(topic, "cdr", schema, {"offered_qos_profiles": ""})
            self._channels[topic] = ch
        return ch

    def write(self, topic: str, msg, sim_time_s: float) -> None:
        data = bytes(typestore().serialize_cdr(msg, TOPICS[topic]))
        t = int(round(sim_time_s * 1e9))
        self._writer.add_message(self._channel(topic), t, data, t, self.counts.get(topic, 0))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        if self._file is not None:
            self._writer.finish()
            self._file.close()
            self._file = None
