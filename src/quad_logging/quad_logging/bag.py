"""
Record graph messages and write them as one rosbag2 (MCAP) with `rosbags`.

Messages are kept as the CDR bytes of the messages rclpy received
(`rclpy.serialization.serialize_message`, cut to the message's length), so the bag holds what
was on the wire; `ros2 bag info/play`, Foxglove and the mcap readers read it.

Timeline: a message's log time is the time of the sample it belongs to (its header stamp, in
the graph's clock: simulated time in lockstep), and an episode's bag starts at its first
sample: what was sent before the episode (the setpoint that takes effect "now", zero-stamped)
is logged at the episode's start, when it took effect. Each topic's connection carries the QoS
its publishers offered (`offered_qos_profiles`), as rosbag2 records it, so `ros2 bag play`
republishes with the same reliability and durability.
"""
from pathlib import Path
import shutil

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def exact_cdr(msgtype, data):
    """
    Return CDR bytes cut to the message's own length.

    rclpy's `serialize_message` (Jazzy, Fast DDS) returns its buffer with up to 8 bytes past
    the end of the message; `ros2 bag` and rosbags reject such records, so they are cut here.
    """
    data = bytes(data)
    msgdef = TYPESTORE.get_msgdef(msgtype)
    little = bool(data[1])
    parse = msgdef.deserialize_cdr_le if little else msgdef.deserialize_cdr_be
    _, end = parse(data[4:], 0, msgdef.cls, TYPESTORE)
    return data[:4 + end]


def _qos_time(duration):
    sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
    return QosTime(sec, nsec)


def bag_qos(profile):
    """Return an rclpy QoSProfile (a publisher's offer) as the rosbags Qos a bag stores."""
    return Qos(
        history=QosHistory(int(profile.history)), depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_qos_time(profile.deadline), lifespan=_qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


class BagBuffer:
    """
    Raw messages of one run, in arrival order: (topic, msgtype, time [ns], CDR bytes).

    `qos` maps a topic to the rosbags Qos list its publishers offered (see `bag_qos`).
    """

    def __init__(self):
        self.records = []
        self.qos = {}

    def add(self, topic, msgtype, time_ns, cdr_bytes):
        """Keep one message."""
        self.records.append((topic, msgtype, int(time_ns), exact_cdr(msgtype, cdr_bytes)))

    def start_at(self, t0_ns):
        """Log what was sent before the episode's first sample (`t0_ns` [ns]) at t0_ns."""
        self.records = [(topic, msgtype, max(int(t0_ns), time_ns), data)
                        for topic, msgtype, time_ns, data in self.records]

    def write(self, path):
        """Write the messages as an MCAP rosbag2 folder at `path` (replaced if it exists)."""
        path = Path(path)
        if path.exists():
            shutil.rmtree(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            connections = {}
            for topic, msgtype, time_ns, data in sorted(self.records, key=lambda r: r[2]):
                if topic not in connections:
                    connections[topic] = writer.add_connection(
                        topic, msgtype, typestore=TYPESTORE,
                        offered_qos_profiles=self.qos.get(topic, ()))
                writer.write(connections[topic], time_ns, data)
        return path


def read_bag(path):
    """Return {topic: [(time [ns], message), ...]} of a rosbag2 folder, deserialised."""
    out = {}
    with Reader(Path(path)) as reader:
        for connection, time_ns, data in reader.messages():
            msg = TYPESTORE.deserialize_cdr(data, connection.msgtype)
            out.setdefault(connection.topic, []).append((time_ns, msg))
    return out
