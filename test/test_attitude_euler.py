"""
attitude_euler: every /attitude sample as roll, pitch, yaw [deg] on /attitude_euler_deg.

GIVEN `ros2 run quad_logging attitude_euler` (a real process) WHEN the test publishes Imu
samples of known angles on /attitude (sensor data QoS, as plant_sim and serial_bridge do) THEN
each comes back as a Vector3Stamped in degrees with the sample's stamp and frame, and as a
PoseStamped in frame `world` (what RViz shows with that fixed frame) with the sample's stamp
and quaternion.
"""
import math

from geometry_msgs.msg import PoseStamped, Vector3Stamped
from quad_attitude_control import interface as itf
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu

from conftest import spin_until

ANGLES_DEG = [(10.0, -20.0, 170.0), (-5.5, 30.0, -179.0), (0.0, 0.0, 45.0)]


def test_attitude_euler_republishes_each_sample_in_degrees(start_node, rclpy_node):
    node = start_node('quad_logging', 'attitude_euler')
    got, poses = {}, {}
    rclpy_node.create_subscription(
        Vector3Stamped, itf.absolute('attitude_euler_deg'),
        lambda m: got.setdefault(m.header.stamp.sec, m), qos_profile_sensor_data)
    rclpy_node.create_subscription(
        PoseStamped, itf.absolute('stand_pose'),
        lambda m: poses.setdefault(m.header.stamp.sec, m), qos_profile_sensor_data)
    pub = rclpy_node.create_publisher(Imu, itf.absolute(itf.ATTITUDE_TOPIC),
                                      qos_profile_sensor_data)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0
                      and rclpy_node.count_publishers(itf.absolute('attitude_euler_deg')) > 0,
                      30.0), node.log()

    def publish_all():
        for sec, angles in enumerate(ANGLES_DEG, start=1):
            msg = Imu()
            msg.header.stamp.sec, msg.header.frame_id = sec, itf.FRAME_ID
            q = itf.euler_to_quaternion(*(math.radians(a) for a in angles))
            msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q
            pub.publish(msg)
    for _ in range(20):                      # best effort: publish again until all arrived
        publish_all()
        if spin_until(rclpy_node, lambda: len(got) == len(poses) == len(ANGLES_DEG), 1.0):
            break
    assert len(got) == len(poses) == len(ANGLES_DEG), (got, poses, node.log())
    for sec, angles in enumerate(ANGLES_DEG, start=1):
        m = got[sec]
        assert m.header.frame_id == itf.FRAME_ID
        assert math.isclose(m.vector.x, angles[0], abs_tol=1e-9)
        assert math.isclose(m.vector.y, angles[1], abs_tol=1e-9)
        assert math.isclose(m.vector.z, angles[2], abs_tol=1e-9)
        p = poses[sec]
        assert p.header.frame_id == 'world'
        q = itf.euler_to_quaternion(*(math.radians(a) for a in angles))
        o = p.pose.orientation
        assert all(math.isclose(a, b, abs_tol=1e-12) for a, b in zip((o.x, o.y, o.z, o.w), q))
        assert (p.pose.position.x, p.pose.position.y, p.pose.position.z) == (0.0, 0.0, 0.0)
