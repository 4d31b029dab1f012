"""How ROS 2 topics look on Zenoh, in the two key modes a robot may speak (pure: names and bytes).

- `bridge`: zenoh-bridge-ros2dds (zenoh-plugin-ros2dds, `ros2_name_to_key_expr`) maps the DDS
  topic `/scan` to the key `scan`, under the namespace the bridge is given (`--namespace`), and
  carries the CDR bytes as they are (4-byte encapsulation header included). The type is not in
  the key.
- `rmw`: rmw_zenoh_cpp 0.2.x, the Zenoh middleware of ROS 2 Jazzy (`docs/design.md`,
  `liveliness_utils.cpp`, `attachment_helpers.cpp` of the jazzy branch). A topic's key is
  `<domain>/<topic without its leading slash>/<DDS type name>/<RIHS01 type hash>`, e.g.
  `0/scan/sensor_msgs::msg::dds_::LaserScan_/RIHS01_64c1...`; every sample carries a 33-byte
  attachment (sequence number int64 LE, source timestamp ns int64 LE, the byte 0x10 that is
  the length of the next field, the 16-byte publisher GID) and a subscriber drops a sample
  without one; each node, publisher and subscription holds a liveliness token
  `@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/<namespace>/<node>
  [/<topic>/<type>/<hash>/<qos>]`, names mangled (`/` -> `%`, empty -> `%`), so `ros2 topic
  list` and `ros2 node list` see us.

The types' hashes come from `rosbags` (`services.recorder.ros2.type_hash`); Humble has no type
hashes, so its rmw_zenoh keys differ (`TypeHashNotSupported`): Jazzy or later is what `rmw` speaks.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

MODES = ("bridge", "rmw")

SCAN, ODOM, TF, TWIST = ("sensor_msgs/msg/LaserScan", "nav_msgs/msg/Odometry", "tf2_msgs/msg/TFMessage",
                         "geometry_msgs/msg/Twist")

ATTACHMENT_BYTES = 33
GID_BYTES = 16
# rmw_zenoh's QoS field of a token: reliability:durability:history,depth:deadline:lifespan:liveliness,
# empty meaning the default (reliable, volatile, keep last); depth 10 as rclcpp's default queue
DEFAULT_QOS = "::,10:,:,:,,"


class WireError(ValueError):
    """A sample that is not what its key promises (an attachment of the wrong size, ...)."""


def dds_type_name(typename: str) -> str:
    """`sensor_msgs/msg/LaserScan` -> `sensor_msgs::msg::dds_::LaserScan_` (rmw_zenoh's key form)."""
    package, kind, name = typename.split("/")
    return f"{package}::{kind}::dds_::{name}_"


def qualified(topic: str, namespace: str = "") -> str:
    """A topic's fully qualified name: `scan` under `robot1` -> `/robot1/scan`."""
    if topic.startswith("/"):
        return topic
    ns = namespace.strip("/")
    return f"/{ns}/{topic}" if ns else f"/{topic}"


def mangle(name: str) -> str:
    """rmw_zenoh's token form of a name: every `/` becomes `%`; an empty name is `%`."""
    return name.replace("/", "%") if name else "%"


@dataclass(frozen=True)
class Wire:
    """The keys of one robot: its key mode, namespace and (rmw) domain."""

    mode: str = "bridge"
    namespace: str = ""
    domain: int = 0

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"--ros2 {self.mode!r}: expected one of {', '.join(MODES)}")
        if self.domain < 0 or self.domain > 232:
            raise ValueError(f"--domain {self.domain}: a ROS domain id is 0..232")

    def key(self, topic: str, typename: str) -> str:
        from services.recorder.ros2 import type_hash

        name = qualified(topic, self.namespace)
        if self.mode == "bridge":
            return name.strip("/")  # /robot1/scan -> robot1/scan
        return f"{self.domain}/{name.strip('/')}/{dds_type_name(typename)}/{type_hash(typename)}"

    def node_token(self, zid: str, node_id: int, node: str) -> str:
        return f"@ros2_lv/{self.domain}/{zid}/{node_id}/{node_id}/NN/%/{mangle(self._ns())}/{node}"

    def entity_token(self, zid: str, node_id: int, entity_id: int, kind: str, node: str, topic: str,
                     typename: str, qos: str = DEFAULT_QOS) -> str:
        """A publisher's (`MP`) or subscription's (`MS`) token."""
        from services.recorder.ros2 import type_hash

        if kind not in ("MP", "MS"):
            raise ValueError(f"entity kind {kind!r}: expected MP or MS")
        return (f"@ros2_lv/{self.domain}/{zid}/{node_id}/{entity_id}/{kind}/%/{mangle(self._ns())}/{node}/"
                f"{mangle(qualified(topic, self.namespace))}/{dds_type_name(typename)}/{type_hash(typename)}/{qos}")

    def _ns(self) -> str:
        ns = self.namespace.strip("/")
        return f"/{ns}" if ns else ""


def attachment(sequence: int, source_timestamp_ns: int, gid: bytes) -> bytes:
    """rmw_zenoh's per-sample attachment (zenoh-ext serialization of int64, int64, uint8[16])."""
    if len(gid) != GID_BYTES:
        raise WireError(f"a publisher GID is {GID_BYTES} bytes, got {len(gid)}")
    return struct.pack("<qqB16s", sequence, source_timestamp_ns, GID_BYTES, gid)


def parse_attachment(raw: bytes | None) -> tuple[int, int, bytes]:
    """(sequence number, source timestamp ns, GID) of an rmw_zenoh attachment; WireError if it is not one."""
    if raw is None:
        raise WireError("no attachment (rmw_zenoh drops such a sample)")
    if len(raw) != ATTACHMENT_BYTES:
        raise WireError(f"an rmw_zenoh attachment is {ATTACHMENT_BYTES} bytes, got {len(raw)}")
    seq, ts, length, gid = struct.unpack("<qqB16s", raw)
    if length != GID_BYTES:
        raise WireError(f"attachment GID length byte is {length}, expected {GID_BYTES}")
    return seq, ts, gid
