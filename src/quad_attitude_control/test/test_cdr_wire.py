"""The CDR readers and templates of wire.py agree with rclpy's own serializer."""
import math

from hypothesis import given, settings, strategies as st
from quad_attitude_control import wire
from rclpy.serialization import deserialize_message, serialize_message
from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import Imu, JointState

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
names = st.text(alphabet='abcdefghijklmnopqrstuvwxyz_0123456789', max_size=13)
doubles = st.lists(finite, max_size=7)


@settings(max_examples=200, deadline=None)
@given(frame=names, sec=st.integers(-2 ** 31, 2 ** 31 - 1), nsec=st.integers(0, 2 ** 32 - 1),
       q=st.tuples(finite, finite, finite, finite), w=st.tuples(finite, finite, finite),
       cov=finite)
def test_read_imu_returns_the_fields_rclpy_serialized(frame, sec, nsec, q, w, cov):
    m = Imu()
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = q
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
    m.orientation_covariance[8] = cov
    m.angular_velocity_covariance[0] = cov
    m.linear_acceleration.x = 7.0
    stamp, quat, rates = wire.read_imu(serialize_message(m))
    assert stamp == (sec, nsec)
    assert quat == q and rates == w


@settings(max_examples=200, deadline=None)
@given(frame=names, sec=st.integers(0, 2 ** 31 - 1), nsec=st.integers(0, 999_999_999),
       joint_names=st.lists(names, max_size=6), pos=doubles, vel=doubles, eff=doubles)
def test_read_joint_state_effort_returns_what_rclpy_serialized(
        frame, sec, nsec, joint_names, pos, vel, eff):
    m = JointState(name=joint_names, position=pos, velocity=vel, effort=eff)
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
    stamp, effort = wire.read_joint_state_effort(serialize_message(m))
    assert stamp == (sec, nsec)
    assert effort == tuple(eff)
    assert wire.read_joint_state(serialize_message(m)) == (stamp, tuple(joint_names), effort)


@settings(max_examples=200, deadline=None)
@given(frame=names, sec=st.integers(-2 ** 31, 2 ** 31 - 1), nsec=st.integers(0, 2 ** 32 - 1),
       v=st.tuples(st.floats(width=64), finite, finite))
def test_read_vector3_stamped_returns_what_rclpy_serialized(frame, sec, nsec, v):
    m = Vector3Stamped()
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
    m.vector.x, m.vector.y, m.vector.z = v
    stamp, got = wire.read_vector3_stamped(serialize_message(m))
    assert stamp == (sec, nsec)
    assert got[1:] == v[1:] and (got[0] == v[0] or math.isnan(got[0]) and math.isnan(v[0]))


def test_readers_refuse_other_encapsulations():
    data = bytearray(serialize_message(Imu()))
    data[1] = 0                      # CDR big-endian
    assert wire.read_imu(bytes(data)) is None
    assert wire.read_joint_state_effort(bytes(data)) is None
    assert wire.read_stamp(bytes(data)) is None
    data = bytearray(serialize_message(Vector3Stamped()))
    data[1] = 0
    assert wire.read_vector3_stamped(bytes(data)) is None


def _set_effort(m, v):
    m.effort = list(v)


def _set_stamp(m, v):
    m.header.stamp.sec, m.header.stamp.nanosec = v


def test_joint_state_template_bytes_are_rclpy_bytes():
    t = wire.SerializedTemplate(JointState(name=['esc1', 'esc2', 'esc3', 'esc4']), {
        'stamp': ('iI', (123456789, 987654321), _set_stamp),
        'effort': ('4d', (1.25e-3, 2.5e-3, 3.75e-3, 5.0e-3), _set_effort)}, serialize_message)
    esc = (1100.5, 1200.25, 1999.0, math.pi)
    m = deserialize_message(t.fill(stamp=(3, 40), effort=esc), JointState)
    assert tuple(m.effort) == esc and (m.header.stamp.sec, m.header.stamp.nanosec) == (3, 40)
    assert list(m.name) == ['esc1', 'esc2', 'esc3', 'esc4']
    assert wire.read_joint_state_effort(t.last) == ((3, 40), esc)


def test_a_marker_that_is_not_unique_is_refused():
    try:
        wire.SerializedTemplate(JointState(effort=[0.5, 0.5]), {
            'effort': ('d', (0.5,), lambda m, v: None)}, serialize_message)
    except RuntimeError as exc:
        assert 'effort' in str(exc)
    else:
        raise AssertionError('a repeated marker was accepted')


def test_alternating_layouts_are_each_read_right():
    # The reader caches the layout of the last message; a different one must not reuse it.
    a = JointState(name=['esc1', 'esc2', 'esc3', 'esc4'], effort=[1.0, 2.0, 3.0, 4.0])
    b = JointState(name=['e1', 'e2', 'e3', 'e4'], position=[9.0], effort=[5.0, 6.0, 7.0, 8.0])
    b.header.frame_id = 'abcdef'
    data_a, data_b = serialize_message(a), serialize_message(b)
    for _ in range(3):
        assert wire.read_joint_state_effort(data_a)[1] == (1.0, 2.0, 3.0, 4.0)
        assert wire.read_joint_state_effort(data_b)[1] == (5.0, 6.0, 7.0, 8.0)
    # Names of the same byte length in another order are another layout too.
    c = JointState(name=['esc4', 'esc3', 'esc2', 'esc1'], effort=[1.0, 2.0, 3.0, 4.0])
    for _ in range(2):
        assert wire.read_joint_state(data_a)[1] == ('esc1', 'esc2', 'esc3', 'esc4')
        assert wire.read_joint_state(serialize_message(c))[1] == ('esc4', 'esc3', 'esc2', 'esc1')


def test_stamp_ns_reads_the_header_stamp_in_either_byte_order():
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    data = serialize_message(msg)
    assert wire.stamp_ns(data) == 12_000_000_345
    big = b'\x00\x00' + data[2:4] + (12).to_bytes(4, 'big') + (345).to_bytes(4, 'big')
    assert wire.stamp_ns(big) == 12_000_000_345
