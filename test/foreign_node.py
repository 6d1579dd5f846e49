"""A plain rclpy node, written without any project helper, for testing the `ros2` command.

It publishes geometry_msgs/Vector3Stamped on /foreign/vector at 20 Hz (best effort), subscribes
to /foreign/command (std_msgs/String) and republishes what it hears on /foreign/heard
(reliable, transient local), declares a parameter `gain` (double, 1.5) whose on-set callback
rejects negative values with a reason, an integer `count_limit` and a string `label`, and
serves std_srvs/Trigger on /foreign/trigger.
"""
import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import String
from std_srvs.srv import Trigger


class ForeignNode(Node):
    """Publisher, subscriber, validated parameter and Trigger service."""

    def __init__(self):
        super().__init__('foreign_node')
        self.declare_parameter('gain', 1.5)
        self.declare_parameter('count_limit', 5)
        self.declare_parameter('label', 'foreign')
        self.add_on_set_parameters_callback(self.on_set)
        best_effort = QoSProfile(depth=5, reliability=QoSReliabilityPolicy.BEST_EFFORT)
        latched = QoSProfile(
            depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
            durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
        self.vector_pub = self.create_publisher(Vector3Stamped, '/foreign/vector', best_effort)
        self.heard_pub = self.create_publisher(String, '/foreign/heard', latched)
        self.create_subscription(String, '/foreign/command', self.on_command, 10)
        self.create_service(Trigger, '/foreign/trigger', self.on_trigger)
        self.triggers = 0
        self.seq = 0
        self.create_timer(0.05, self.on_timer)

    def on_set(self, params):
        for p in params:
            if p.name == 'gain' and p.value < 0.0:
                return SetParametersResult(successful=False, reason='gain must be >= 0')
        return SetParametersResult(successful=True)

    def on_timer(self):
        msg = Vector3Stamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = 'foreign_frame'
        self.seq += 1
        msg.vector.x = float(self.seq)
        msg.vector.y = self.get_parameter('gain').value
        msg.vector.z = -1.25
        self.vector_pub.publish(msg)

    def on_command(self, msg):
        self.get_logger().info(f'heard: {msg.data}')
        self.heard_pub.publish(String(data=f'heard: {msg.data}'))

    def on_trigger(self, request, response):
        self.triggers += 1
        response.success = True
        response.message = f'triggered {self.triggers}'
        return response


def main():
    rclpy.init()
    node = ForeignNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
