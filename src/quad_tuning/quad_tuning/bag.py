"""
Record graph messages and write them as one rosbag2 (MCAP) with `rosbags`.

Messages are kept as the CDR bytes of the messages rclpy received
(`rclpy.serialization.serialize_message`, cut to the message's length), so the bag holds what
was on the wire; `ros2 bag info/play` and Foxglove read it.
"""
from pathlib import Path
import shutil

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


class BagBuffer:
    """Raw messages of one run, in arrival order: (topic, msgtype, time [ns], CDR bytes)."""

    def __init__(self):
        self.records = []

    def add(self, topic, msgtype, time_ns, cdr_bytes):
        """Keep one message."""
        self.records.append((topic, msgtype, int(time_ns), exact_cdr(msgtype, cdr_bytes)))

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
                    connections[topic] = writer.add_connection(topic, msgtype,
                                                               typestore=TYPESTORE)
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
