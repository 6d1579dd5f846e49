"""
The live view's channels (quad_logging.live_feed) without ROS: what a sink receives.

GIVEN a LiveFeed whose context logs into an MCAP file (foxglove-sdk's own sink) WHEN graph
messages are fed as the nodes publish them (rclpy-serialized CDR, padding included) THEN the
MCAP holds them unchanged under their ros2msg schemas, and the derived channels carry the
transform, the attitude and setpoint in degrees, the controller signals and the link health of
the same samples; the JointState fast path reads what rosbags reads.
"""
import json
import math

import foxglove
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from quad_attitude_control import interface as itf
from quad_logging import live_feed
from rclpy.serialization import serialize_message

# the resolved names the view sees on the graph
ATTITUDE = itf.absolute(itf.ATTITUDE_TOPIC)
SETPOINT = itf.absolute(itf.SETPOINT_TOPIC)
STATE = itf.absolute(itf.STATE_TOPIC)
DIAGNOSTICS = itf.absolute(itf.DIAGNOSTICS_TOPIC)


def imu_bytes(stamp_ns, rpy):
    from sensor_msgs.msg import Imu
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = itf.FRAME_ID
    q = itf.euler_to_quaternion(*rpy)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q
    return serialize_message(msg)


def setpoint_bytes(stamp_ns, r):
    from geometry_msgs.msg import Vector3Stamped
    msg = Vector3Stamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.vector.x, msg.vector.y, msg.vector.z = r
    return serialize_message(msg)


def state_bytes(stamp_ns, values):
    from sensor_msgs.msg import JointState
    msg = JointState(name=list(values), position=[float(v) for v in values.values()])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    return serialize_message(msg)


def link_bytes(frames_lost):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    status = DiagnosticStatus(name=live_feed.LINK_STATUS, level=DiagnosticStatus.WARN,
                              values=[KeyValue(key='frames_lost', value=str(frames_lost)),
                                      KeyValue(key='telemetry_age_ms', value='inf'),
                                      KeyValue(key='link_state', value='up')])
    return serialize_message(DiagnosticArray(status=[status]))


def read_mcap(path):
    out = {}
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message in reader.iter_messages():
            out.setdefault(channel.topic, []).append((schema, channel, message))
    return out


def test_sink_gets_graph_messages_and_derived_channels(tmp_path):
    feed = live_feed.LiveFeed()
    for topic, msgtype in ((ATTITUDE, itf.ATTITUDE_TYPE),
                           (SETPOINT, itf.SETPOINT_TYPE),
                           (STATE, itf.STATE_TYPE),
                           (DIAGNOSTICS, 'diagnostic_msgs/msg/DiagnosticArray')):
        feed.add_topic(topic, msgtype)
    writer = foxglove.open_mcap(str(tmp_path / 'feed.mcap'), context=feed.context)
    t0 = 5_000_000_000
    sent = {}
    feed.on_message(SETPOINT, setpoint_bytes(0, (0.0, 0.0, 0.0)), 1)
    feed.on_message(SETPOINT, setpoint_bytes(t0 + 40_000_000, (0.2, -0.1, 0.0)), 2)
    for k in range(5):
        stamp = t0 + k * 20_000_000
        rpy = (0.01 * k, -0.02 * k, 0.03)
        data = imu_bytes(stamp, rpy)
        sent[stamp] = (data, rpy)
        assert feed.on_message(ATTITUDE, data, 1000 + k) is None
        state = {'roll.kp': 1.0 + k, 'roll.kd': 0.1, 'pitch.w_lower': math.nan, 'esc1': 1100.0}
        assert feed.on_message(STATE, state_bytes(stamp, state), 1000 + k) is None
    feed.on_message(DIAGNOSTICS, link_bytes(3), 2000)
    assert feed.on_message(STATE, b'\x00\x01\x00\x00garbage', 3000) is not None
    writer.close()
    got = read_mcap(tmp_path / 'feed.mcap')
    schema, channel, _ = got[ATTITUDE][0]
    assert (schema.name, schema.encoding, channel.message_encoding) == (
        itf.ATTITUDE_TYPE, 'ros2msg', 'cdr')
    assert [bytes(m.data) for _, _, m in got[ATTITUDE]] == \
        [sent[s][0] for s in sorted(sent)]                  # passed through unchanged
    tf = live_feed.decode(bytes(got[live_feed.TF_TOPIC][2][2].data), live_feed.TF_TYPE)
    (transform,) = tf.transforms
    assert itf.stamp_to_ns(transform.header.stamp) == t0 + 2 * 20_000_000
    q = itf.euler_to_quaternion(*sent[t0 + 40_000_000][1])
    r = transform.transform.rotation
    assert (r.x, r.y, r.z, r.w) == q
    degs = [json.loads(m.data) for _, _, m in got[live_feed.ATTITUDE_DEG_TOPIC]]
    assert [m.log_time for _, _, m in got[live_feed.ATTITUDE_DEG_TOPIC]] == list(
        range(1000, 1005))
    assert degs[1]['roll_setpoint'] == 0.0                   # zero stamp: in effect from now
    assert degs[2]['roll_setpoint'] == pytest.approx(math.degrees(0.2))   # at its stamp
    assert degs[4]['pitch'] == pytest.approx(math.degrees(-0.08))
    signals = [json.loads(m.data) for _, _, m in got[live_feed.CONTROLLER_TOPIC]]
    assert [s['roll_kp'] for s in signals] == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert 'pitch_w_lower' not in signals[0] and signals[0]['esc1'] == 1100.0
    (link,) = [json.loads(m.data) for _, _, m in got[live_feed.LINK_TOPIC]]
    assert link == {'level': 1, 'frames_lost': 3.0}


def test_joint_state_reader_matches_rosbags_and_follows_changes():
    reader = live_feed.JointStateReader()
    names = [f'roll.s{i}' for i in range(31)]
    for k in range(4):
        values = np.arange(31) * (k + 1) + 0.5
        if k == 3:                       # a different layout: learned again, still right
            names = names[:5]
            values = values[:5]
        data = state_bytes(k * 1000, dict(zip(names, values)))
        got_names, got_values = reader.read(data)
        ref = live_feed.decode(data, itf.STATE_TYPE)
        assert got_names == tuple(ref.name) and got_values == tuple(ref.position)
