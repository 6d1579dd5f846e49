"""
The graph's hot messages as CDR bytes: pre-serialized templates out, direct field reads in.

rclpy converts every message between Python and C on publish and take; for sensor_msgs/Imu
and JointState that conversion is most of a lockstep step (measured: deserializing an Imu
~40 us, a 4-name JointState ~20 us, publishing a JointState ~12 us, against ~4 us to publish
bytes). The nodes therefore publish bytes from `SerializedTemplate` and subscribe with
`raw=True`, reading the few fields they use with `read_imu` / `read_joint_state_effort` /
`read_vector3_stamped` (the controller's setpoints: rclpy took ~57 us per Vector3Stamped on the
loaded VM, so a flood of setpoints held up the answers to /attitude).

The readers follow the XCDR1 little-endian layout that rmw_fastrtps writes for these types
(4-byte encapsulation header, then each field aligned to its size, counted from the end of
that header); any other encapsulation returns None so the caller can fall back to rclpy's
`deserialize_message`. Pure: no rclpy import (the templates take rclpy's serializer as an
argument).
"""
import struct

_LE_CDR = b'\x00\x01'                    # the CDR_LE (XCDR1) encapsulation identifier
_BASE = 4                                 # alignment counts from the end of the header
_STAMP = struct.Struct('<iI')
_U32 = struct.Struct('<I')
_QUAT_RATES = struct.Struct('<4d72x3d')   # orientation, covariance[9] skipped, rates
_VEC3 = struct.Struct('<3d')


class SerializedTemplate:
    """
    A message serialized once (CDR) whose fixed-offset fields are then overwritten in place.

    Publishing the bytes skips rclpy's per-message Python-to-C conversion. `setters` maps a
    name to (struct format, marker values, setter): the marker values are set on `msg` before
    serializing and located in the bytes, so the offsets come from the real serializer, not
    from a hand-written layout.
    """

    def __init__(self, msg, setters, serialize):
        """Serialize `msg` with `serialize` after the setters wrote their marker values."""
        for fmt, values, setter in setters.values():
            setter(msg, values)
        self._buf = bytearray(serialize(msg))
        self._at = {}
        for name, (fmt, values, _) in setters.items():
            marker = struct.pack('<' + fmt, *values)
            offset = self._buf.find(marker)
            if offset < 0 or self._buf.find(marker, offset + 1) >= 0:
                raise RuntimeError(f'cannot locate field {name} in the serialized message')
            self._at[name] = (struct.Struct('<' + fmt), offset)
        self.last = bytes(self._buf)

    def fill(self, **values):
        """Write the named fields (tuples) and return the message as bytes (also `last`)."""
        for name, v in values.items():
            st, offset = self._at[name]
            st.pack_into(self._buf, offset, *v)
        self.last = bytes(self._buf)
        return self.last


def _align(offset, size):
    rel = offset - _BASE
    return offset + (-rel) % size


def _skip_header(data):
    # std_msgs/Header: stamp (int32 sec, uint32 nanosec), then the frame_id string.
    (n,) = _U32.unpack_from(data, 12)
    return 16 + n


def read_stamp(data):
    """Return (sec, nanosec) of the header.stamp of stamped CDR bytes, or None if not LE."""
    if data[:2] != _LE_CDR:
        return None
    return _STAMP.unpack_from(data, 4)


def stamp_ns(data):
    """Return header.stamp [ns] of stamped CDR bytes, either byte order (it leads the message)."""
    sec, nanosec = struct.unpack_from('<iI' if data[1] else '>iI', data, 4)
    return sec * 1_000_000_000 + nanosec


def read_imu(data):
    """
    Return ((sec, nanosec), (qx, qy, qz, qw), (p, q, r)) from sensor_msgs/Imu CDR bytes.

    None if the bytes are not little-endian XCDR1 (deserialize them with rclpy instead).
    """
    if data[:2] != _LE_CDR:
        return None
    stamp = _STAMP.unpack_from(data, 4)
    v = _QUAT_RATES.unpack_from(data, _align(_skip_header(data), 8))
    return stamp, v[:4], v[4:]


def read_vector3_stamped(data):
    """
    Return ((sec, nanosec), (x, y, z)) from geometry_msgs/Vector3Stamped CDR bytes.

    None if the bytes are not little-endian XCDR1 (deserialize them with rclpy instead).
    """
    if data[:2] != _LE_CDR:
        return None
    return _STAMP.unpack_from(data, 4), _VEC3.unpack_from(data, _align(_skip_header(data), 8))


# The layout of the last JointState read: (length, bytes from the frame_id to the effort count,
# offset of the effort values, their count, the names). A stream from one publisher keeps its
# layout, so the next message is read with one comparison (the names are in the compared
# bytes: the same tuple object comes back); any difference falls back to the full walk.
_effort_layout = (0, b'', 0, 0, ())


def _effort_at(data):
    at = _align(_skip_header(data), 4)
    (count,) = _U32.unpack_from(data, at)
    at += 4
    names = []
    for _ in range(count):
        at = _align(at, 4)
        (n,) = _U32.unpack_from(data, at)
        names.append(bytes(data[at + 4:at + 3 + n]).decode('utf-8', 'replace'))   # no NUL
        at += 4 + n
    for _ in range(2):                    # position, velocity: skip
        at = _align(at, 4)
        (n,) = _U32.unpack_from(data, at)
        at += 4
        if n:
            at = _align(at, 8) + 8 * n
    at = _align(at, 4)
    (n,) = _U32.unpack_from(data, at)
    return at, n, tuple(names)


def read_joint_state(data):
    """
    Return ((sec, nanosec), names tuple, effort tuple) from sensor_msgs/JointState CDR bytes.

    None if the bytes are not little-endian XCDR1 (deserialize them with rclpy instead).
    Messages with the same layout (names included) return the same names tuple object.
    """
    global _effort_layout
    if data[:2] != _LE_CDR:
        return None
    length, prefix, values_at, n, names = _effort_layout
    if len(data) != length or data[12:12 + len(prefix)] != prefix:
        count_at, n, names = _effort_at(data)
        values_at = _align(count_at + 4, 8) if n else count_at + 4
        _effort_layout = (len(data), bytes(data[12:count_at + 4]), values_at, n, names)
    return _STAMP.unpack_from(data, 4), names, struct.unpack_from(f'<{n}d', data, values_at)


def read_joint_state_effort(data):
    """
    Return ((sec, nanosec), effort tuple) from sensor_msgs/JointState CDR bytes.

    None if the bytes are not little-endian XCDR1 (deserialize them with rclpy instead).
    """
    out = read_joint_state(data)
    return None if out is None else (out[0], out[2])
