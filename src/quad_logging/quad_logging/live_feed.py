"""
What the live view serves over Foxglove's WebSocket protocol (foxglove-sdk), without rclpy.

Every graph topic goes out as it is on the wire: CDR bytes on a channel whose schema is the
type's ros2msg definition (with its dependencies, as rosbag2 and MCAP store it), so Foxglove
decodes it like a ROS 2 connection. Beside them a few derived channels that the committed
layout (config/foxglove/stand_layout.json) plots without message-path arithmetic:

- /live_view/tf (tf2_msgs/msg/TFMessage, CDR): world -> stand, the /attitude quaternion, stamped
  with the sample (the 3D panel reads it as it reads /tf).
- /live_view/attitude_deg (JSON): roll, pitch, yaw and the setpoint in effect at that sample
  (roll_setpoint, ...), in degrees, one message per /attitude sample.
- /live_view/controller (JSON): the /controller/state signals by name, '.' made '_'
  (roll_kp, roll_kd, ..., esc1..esc4, failsafe).
- /live_view/link (JSON): the serial bridge's link health from /diagnostics (level, frames_lost,
  crc_errors, sequence_gaps, telemetry_age_ms, command_echo_ms_median, ...), numbers only.

Derived channels are computed only while a client subscribes to them.
"""
import bisect
import json
import math
import struct

import foxglove
from rosbags.typesys import Stores, get_typestore

from quad_attitude_control import interface as itf
from quad_attitude_control import wire

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
TF_TOPIC = '/live_view/tf'
ATTITUDE_DEG_TOPIC = '/live_view/attitude_deg'
CONTROLLER_TOPIC = '/live_view/controller'
LINK_TOPIC = '/live_view/link'
WORLD_FRAME = 'world'
LINK_STATUS = 'serial_bridge: link'
LINK_KEYS = ('frames_ok', 'crc_errors', 'bad_length', 'bytes_skipped', 'unknown_frames',
             'sequence_gaps', 'frames_lost', 'telemetry_age_ms', 'command_echo_ms_median',
             'command_echo_ms_max', 'reconnects', 'attitude_to_esc_ms_median')
ATTITUDE_FIELDS = tuple(a for axis in itf.AXES for a in (axis, f'{axis}_setpoint'))


TF_TYPE = 'tf2_msgs/msg/TFMessage'


def json_object(keys, values):
    """
    Return the JSON text of {key: value} for the finite values (floats), as bytes.

    A plain format of repr() is valid JSON for finite floats and ~5x cheaper than json.dumps
    of a dict at 50 Hz x 31 signals; NaN and infinities (no JSON for them) are left out.
    """
    parts = [f'"{k}":{v!r}' for k, v in zip(keys, values) if math.isfinite(v)]
    return ('{' + ','.join(parts) + '}').encode()


def _json_schema(name, properties=None):
    doc = {'type': 'object', 'title': name}
    if properties is None:
        doc['additionalProperties'] = {'type': 'number'}
    else:
        doc['properties'] = {n: {'type': 'number'} for n in properties}
    return foxglove.Schema(name=name, encoding='jsonschema', data=json.dumps(doc).encode())


def tf_template():
    """
    Return a wire.SerializedTemplate of a one-transform TFMessage world -> stand (CDR).

    Its `stamp` (sec, nanosec) and `rotation` (x, y, z, w) are then written in place: ~1 us
    per sample instead of ~300 us for serializing the message each time.
    """
    t = TYPESTORE.types
    msg = t[TF_TYPE](transforms=[t['geometry_msgs/msg/TransformStamped'](
        header=t['std_msgs/msg/Header'](
            stamp=t['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=WORLD_FRAME),
        child_frame_id=itf.FRAME_ID,
        transform=t['geometry_msgs/msg/Transform'](
            translation=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
            rotation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))])
    first = msg.transforms[0]

    def set_stamp(m, v):
        first.header.stamp.sec, first.header.stamp.nanosec = v

    def set_rotation(m, v):
        r = first.transform.rotation
        r.x, r.y, r.z, r.w = v

    return wire.SerializedTemplate(msg, {
        'stamp': ('iI', (0x5A5A5A5A, 0x3C3C3C3C), set_stamp),
        'rotation': ('4d', (0.123456789, 0.234567891, 0.345678912, 0.456789123), set_rotation),
    }, lambda m: bytes(TYPESTORE.serialize_cdr(m, TF_TYPE)))


def ros2msg_schema(msgtype):
    """Return the foxglove Schema (ros2msg) of a ROS 2 message type; KeyError if unknown."""
    text, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)
    return foxglove.Schema(name=msgtype, encoding='ros2msg', data=text.encode())


def decode(data, msgtype):
    """
    Deserialize CDR bytes with rosbags, ignoring padding past the message's end.

    The project's nodes publish rclpy-serialized templates that end with up to 8 bytes of
    padding; rosbags' deserialize_cdr refuses those, its message parser does not.
    """
    msgdef = TYPESTORE.get_msgdef(msgtype)
    parse = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
    return parse(data[4:], 0, msgdef.cls, TYPESTORE)[0]


def known_type(msgtype):
    """Return True if the live view has a message definition of `msgtype`."""
    return msgtype in TYPESTORE.fielddefs


def _align(offset, size):
    # XCDR1: alignment counts from the end of the 4-byte encapsulation header
    return offset + (-(offset - 4)) % size


def _positions_at(data):
    """Return (offset, count) of the position values of little-endian JointState CDR bytes."""
    (n,) = struct.unpack_from('<I', data, 12)             # header.frame_id length
    at = _align(16 + n, 4)
    (names,) = struct.unpack_from('<I', data, at)
    at += 4
    for _ in range(names):
        at = _align(at, 4)
        (n,) = struct.unpack_from('<I', data, at)
        at += 4 + n
    at = _align(at, 4)
    (count,) = struct.unpack_from('<I', data, at)
    at += 4
    return (_align(at, 8) if count else at), count


class JointStateReader:
    """
    Names and positions of sensor_msgs/JointState CDR bytes, fast for a steady publisher.

    /controller/state keeps its names and layout from one message to the next, so once a
    message was parsed (rosbags, ~100 us for 31 names) the next one with the same length and
    the same bytes from the frame_id to its positions is read with one comparison and one
    struct unpack (a few us).
    """

    def __init__(self):
        self._layout = None          # (length, bytes [12:offset], names, offset, count)

    def read(self, data):
        """Return (names, positions) of a JointState."""
        layout = self._layout
        if layout is not None and len(data) == layout[0] and \
                data[12:layout[3]] == layout[1]:
            return layout[2], struct.unpack_from(f'<{layout[4]}d', data, layout[3])
        msg = decode(data, itf.STATE_TYPE)
        names, positions = tuple(msg.name), tuple(float(v) for v in msg.position)
        if data[:2] == b'\x00\x01':                       # little-endian XCDR1
            offset, count = _positions_at(data)
            found = struct.unpack_from(f'<{count}d', data, offset) if count == len(
                positions) else ()
            if found and all(a == b or (a != a and b != b) for a, b in zip(found, positions)):
                self._layout = (len(data), bytes(data[12:offset]), names, offset, count)
        return names, positions


class SetpointSchedule:
    """The /attitude_setpoint breakpoints seen so far: each takes effect at its stamp [ns]."""

    def __init__(self):
        self.stamps = []
        self.values = []
        self.latest_sample_ns = 0

    def add(self, stamp_ns, r):
        """Add a breakpoint; a zero stamp means now (at the newest sample seen)."""
        stamp_ns = stamp_ns or self.latest_sample_ns
        i = bisect.bisect_right(self.stamps, stamp_ns)
        self.stamps.insert(i, stamp_ns)
        self.values.insert(i, r)
        del self.stamps[:-itf.SETPOINT_QOS_DEPTH], self.values[:-itf.SETPOINT_QOS_DEPTH]

    def at(self, stamp_ns):
        """Return the setpoint [rad] in effect at `stamp_ns`, or NaNs before the first one."""
        self.latest_sample_ns = max(self.latest_sample_ns, stamp_ns)
        i = bisect.bisect_right(self.stamps, stamp_ns)
        return self.values[i - 1] if i else (math.nan,) * 3


class LiveFeed:
    """Foxglove channels of one server (their own foxglove Context) and the derived signals."""

    def __init__(self, context=None):
        self.context = context or foxglove.Context()
        self.channels = {}
        self.setpoints = SetpointSchedule()
        self._joint_state = JointStateReader()
        self._keys = {}
        ctx = self.context
        self._tf = tf_template()
        self.tf = foxglove.Channel(TF_TOPIC, message_encoding='cdr',
                                   schema=ros2msg_schema(TF_TYPE), context=ctx)
        self.attitude_deg = foxglove.Channel(
            ATTITUDE_DEG_TOPIC, message_encoding='json',
            schema=_json_schema('live_view/AttitudeDeg', ATTITUDE_FIELDS), context=ctx)
        self.controller = foxglove.Channel(
            CONTROLLER_TOPIC, message_encoding='json',
            schema=_json_schema('live_view/ControllerSignals'), context=ctx)
        self.link = foxglove.Channel(
            LINK_TOPIC, message_encoding='json',
            schema=_json_schema('live_view/LinkHealth', ('level',) + LINK_KEYS), context=ctx)

    def add_topic(self, topic, msgtype, schema=None):
        """Advertise `topic` (CDR, ros2msg schema of `msgtype` unless `schema` is given)."""
        if topic in self.channels:
            return self.channels[topic]
        channel = foxglove.Channel(topic, message_encoding='cdr',
                                   schema=schema or ros2msg_schema(msgtype),
                                   context=self.context)
        self.channels[topic] = channel
        return channel

    def on_message(self, topic, data, log_time_ns):
        """
        Pass one message (CDR bytes) through and update the derived channels it feeds.

        Returns None, or the text of an error of a derived channel (a message that does not
        parse as its type): the message itself was passed through all the same.
        """
        channel = self.channels.get(topic)
        if channel is not None and channel.has_sinks():
            channel.log(data, log_time=log_time_ns)
        try:
            self._derive(topic, data, log_time_ns)
        except Exception as exc:        # a foreign publisher's bad bytes must not stop the view
            return f'{topic}: {exc.__class__.__name__}: {exc}'
        return None

    def _derive(self, topic, data, log_time_ns):
        if topic == itf.absolute(itf.ATTITUDE_TOPIC):
            self._attitude(data, log_time_ns)
        elif topic == itf.absolute(itf.SETPOINT_TOPIC):
            msg = decode(data, itf.SETPOINT_TYPE)
            v = msg.vector
            self.setpoints.add(itf.stamp_to_ns(msg.header.stamp), (v.x, v.y, v.z))
        elif topic == itf.absolute(itf.STATE_TOPIC) and self.controller.has_sinks():
            names, positions = self._joint_state.read(data)
            keys = self._keys.get(names)
            if keys is None:
                keys = self._keys[names] = tuple(n.replace('.', '_') for n in names)
            self.controller.log(json_object(keys, positions), log_time=log_time_ns)
        elif topic == itf.absolute(itf.DIAGNOSTICS_TOPIC) and self.link.has_sinks():
            self._link(data, log_time_ns)

    def _attitude(self, data, log_time_ns):
        sample = wire.read_imu(data)
        if sample is None:
            msg = decode(data, itf.ATTITUDE_TYPE)
            o, w = msg.orientation, msg.angular_velocity
            sample = ((msg.header.stamp.sec, msg.header.stamp.nanosec),
                      (o.x, o.y, o.z, o.w), (w.x, w.y, w.z))
        (sec, nsec), q, _ = sample
        stamp_ns = sec * 1_000_000_000 + nsec
        r = self.setpoints.at(stamp_ns)
        if self.tf.has_sinks():
            self.tf.log(self._tf.fill(stamp=(sec, nsec), rotation=q), log_time=log_time_ns)
        if self.attitude_deg.has_sinks():
            y = itf.quaternion_to_euler(*q)
            values = [math.degrees(v) for i in range(3) for v in (y[i], r[i])]
            self.attitude_deg.log(json_object(ATTITUDE_FIELDS, values), log_time=log_time_ns)

    def _link(self, data, log_time_ns):
        msg = decode(data, 'diagnostic_msgs/msg/DiagnosticArray')
        for status in msg.status:
            if status.name != LINK_STATUS:
                continue
            values = {'level': int.from_bytes(bytes(status.level), 'little')
                      if isinstance(status.level, (bytes, bytearray)) else int(status.level)}
            for kv in status.values:
                if kv.key in LINK_KEYS:
                    try:
                        values[kv.key] = float(kv.value)
                    except ValueError:
                        continue
                    if not math.isfinite(values[kv.key]):
                        del values[kv.key]
            self.link.log(values, log_time=log_time_ns)
