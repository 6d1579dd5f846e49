"""
Record graph messages and write them as one rosbag2 (MCAP) with `rosbags`.

Messages are kept as the CDR bytes rclpy received (`rclpy.serialization.serialize_message`), so
the bag holds exactly what was on the wire; `ros2 bag info/play` and Foxglove read it.
"""
from pathlib import Path
import shutil

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class BagBuffer:
    """Raw messages of one run, in arrival order: (topic, msgtype, time [ns], CDR bytes)."""

    def __init__(self):
        self.records = []

    def add(self, topic, msgtype, time_ns, cdr_bytes):
        """Keep one message."""
        self.records.append((topic, msgtype, int(time_ns), bytes(cdr_bytes)))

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
