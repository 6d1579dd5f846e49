"""
The setpoint_player node: plays a scenario's setpoint schedule on /attitude_setpoint.

Each breakpoint (t, r) of the scenario is published `lead_s` ahead of time with
header.stamp = episode start + t, so the controller switches exactly at that stamp (interface.py:
a setpoint takes effect at its stamp). The episode starts `start_delay_s` after the node's clock
first reads non-zero and `wait_for_subscribers` readers are matched; with use_sim_time that clock
is plant_sim's /clock (lockstep). The default lead sends the whole schedule at once (the reliable
depth-100 QoS keeps it): in lockstep a lead in simulated time would be a few ms of wall time and
the breakpoints could arrive after their stamps; a reader that joins after the start misses them
(volatile QoS), hence the wait.
"""
from geometry_msgs.msg import Vector3Stamped
from quad_attitude_control import interface
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .scenario import load_scenario, ScenarioError


class SetpointPlayer(Node):
    """Publish one scenario's piecewise-constant setpoints ahead of time, stamped."""

    def __init__(self):
        """Declare parameters, load the scenario and start the schedule timer."""
        super().__init__('setpoint_player')
        self.declare_parameter('scenario', 'pulse', ParameterDescriptor(
            description='Scenario name in config/scenarios or a YAML path.'))
        self.declare_parameter('lead_s', 3600.0, ParameterDescriptor(
            description='Publish each breakpoint this long before it is due [s] (default: '
                        'the whole schedule at the start).'))
        self.declare_parameter('wait_for_subscribers', 1, ParameterDescriptor(
            description='Start the episode only once this many readers of '
                        '/attitude_setpoint are matched.'))
        self.declare_parameter('start_delay_s', 1.0, ParameterDescriptor(
            description='Start the episode this long after the clock starts [s].'))
        self.scenario = load_scenario(self.get_parameter('scenario').value)
        self.changes = self.scenario.setpoint_changes()
        self.pub = self.create_publisher(
            Vector3Stamped, interface.SETPOINT_TOPIC,
            QoSProfile(depth=interface.SETPOINT_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
        self.start_ns = None
        self.next = 0
        self.finished = False
        self.create_timer(0.05, self._on_timer)

    def _on_timer(self):
        now = self.get_clock().now().nanoseconds
        if now == 0:
            return                                   # sim time not received yet
        if self.start_ns is None:
            if self.pub.get_subscription_count() < self.get_parameter(
                    'wait_for_subscribers').value:
                return                               # a late reader would miss breakpoints
            self.start_ns = now + int(self.get_parameter('start_delay_s').value * 1e9)
            self.get_logger().info(f"playing scenario '{self.scenario.name}' "
                                   f'({self.scenario.duration_s:g} s) from t = '
                                   f'{self.start_ns / 1e9:.3f} s')
        lead = int(self.get_parameter('lead_s').value * 1e9)
        while self.next < len(self.changes):
            t, r = self.changes[self.next]
            stamp = self.start_ns + int(round(t * 1e9))
            if stamp - lead > now:
                break
            msg = Vector3Stamped()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10 ** 9)
            msg.header.frame_id = interface.FRAME_ID
            msg.vector.x, msg.vector.y, msg.vector.z = (float(v) for v in r)
            self.pub.publish(msg)
            self.next += 1
        end = self.start_ns + int(self.scenario.duration_s * 1e9)
        if not self.finished and now >= end:
            self.finished = True
            self.get_logger().info(f"scenario '{self.scenario.name}' finished")


def main(args=None):
    """Run the setpoint player until Ctrl-C."""
    rclpy.init(args=args)
    try:
        node = SetpointPlayer()
    except ScenarioError as exc:
        print(f'setpoint_player: {exc}')
        rclpy.try_shutdown()
        raise SystemExit(2)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
