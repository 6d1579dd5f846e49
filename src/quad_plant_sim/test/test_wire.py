"""The pre-serialized /attitude and /clock messages of plant_sim equal rclpy's own."""
import math

from quad_plant_sim.plant_sim_node import (_set_clock, _set_orientation, _set_rates, _set_stamp,
                                           SerializedTemplate)
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu


def _imu_template():
    imu = Imu()
    imu.header.frame_id = 'stand'
    imu.linear_acceleration_covariance[0] = -1.0
    return SerializedTemplate(imu, {
        'stamp': ('iI', (123456789, 987654321), _set_stamp),
        'orientation': ('4d', (1.25e-3, 2.5e-3, 3.75e-3, 5.0e-3), _set_orientation),
        'rates': ('3d', (6.25e-3, 7.5e-3, 8.75e-3), _set_rates)})


def test_imu_bytes_deserialize_to_the_values_written():
    t = _imu_template()
    q = (0.1, -0.2, 0.3, math.sqrt(1 - 0.14))
    for stamp, rates in (((12, 340000000), (0.5, -1.5, 2.5)), ((7, 0), (0.0, 0.0, -3.0))):
        m = deserialize_message(t.fill(stamp=stamp, orientation=q, rates=rates), Imu)
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == stamp
        assert (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w) == q
        assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == rates
        assert m.header.frame_id == 'stand' and m.linear_acceleration_covariance[0] == -1.0
        ref = Imu()
        ref.header.frame_id = 'stand'
        ref.linear_acceleration_covariance[0] = -1.0
        _set_stamp(ref, stamp)
        _set_orientation(ref, q)
        _set_rates(ref, rates)
        assert t.last == serialize_message(ref)


def test_clock_bytes():
    t = SerializedTemplate(Clock(), {'clock': ('iI', (123456789, 987654321), _set_clock)})
    m = deserialize_message(t.fill(clock=(5, 20000000)), Clock)
    assert (m.clock.sec, m.clock.nanosec) == (5, 20000000)
