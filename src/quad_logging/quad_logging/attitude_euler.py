"""
The attitude_euler node: /attitude in degrees (rqt_plot, PlotJuggler) and as a pose (RViz).

Subscribes to `attitude` (sensor_msgs/Imu, best effort as the sensor data QoS) and publishes
`attitude_euler_deg` (geometry_msgs/Vector3Stamped [sensor data QoS]): vector.x, .y, .z =
roll, pitch, yaw [deg] of the orientation quaternion (ZYX, REP 103, interface.py's
quaternion_to_euler; yaw in (-180, 180]), header = the /attitude sample's (stamp, frame
`stand`), one message per sample; and `stand_pose` (geometry_msgs/PoseStamped [sensor data
QoS]): the stand's attitude quaternion at the origin of frame `world` (position 0), stamp the
sample's. RViz shows it with Fixed Frame `world` and a Pose display (shape Axes): no transform
is needed, the pose is given in the fixed frame. (Not /tf: the ROS wheels here have no
tf2_msgs type support; docs/logging.md.)

A node of its own, not a topic of plant_sim or serial_bridge (they stay interchangeable, one
conversion for both) nor of the controller (its attitude callback is the control loop's
critical path: a second publish per sample there would cost the loop, and a viewer's topic
must not depend on which controller runs). Start it beside either graph when plotting:
`ros2 run quad_logging attitude_euler` (namespaced with `-r __ns:=/stand2`).
"""
import math

from geometry_msgs.msg import PoseStamped, Vector3Stamped
import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu

from quad_attitude_control import interface as itf
from quad_attitude_control.spinning import spin_until_shutdown

EULER_TOPIC = 'attitude_euler_deg'
POSE_TOPIC = 'stand_pose'
WORLD_FRAME = 'world'       # as the live view's /live_view/tf (quad_logging.live_feed)


def euler_deg(msg):
    """Return (roll, pitch, yaw) [deg] of an Imu message's orientation."""
    q = msg.orientation
    return tuple(math.degrees(a) for a in itf.quaternion_to_euler(q.x, q.y, q.z, q.w))


class AttitudeEuler(Node):
    """Republish every /attitude sample's orientation as Euler angles in degrees."""

    def __init__(self):
        """Create the subscription and the publisher."""
        super().__init__('attitude_euler')
        self.pub = self.create_publisher(Vector3Stamped, EULER_TOPIC, qos_profile_sensor_data)
        self.pose_pub = self.create_publisher(PoseStamped, POSE_TOPIC, qos_profile_sensor_data)
        self.create_subscription(Imu, itf.ATTITUDE_TOPIC, self._on_attitude,
                                 qos_profile_sensor_data)

    def _on_attitude(self, msg):
        out = Vector3Stamped()
        out.header = msg.header
        out.vector.x, out.vector.y, out.vector.z = euler_deg(msg)
        self.pub.publish(out)
        pose = PoseStamped()
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = WORLD_FRAME
        pose.pose.orientation = msg.orientation
        self.pose_pub.publish(pose)


def main(args=None):
    """Run the node until Ctrl-C."""
    rclpy.init(args=args)
    node = AttitudeEuler()
    spin_until_shutdown(node)
    return 0
