"""
The setpoint_player node: plays a scenario's setpoint schedule on /attitude_setpoint.

Each breakpoint (t, r) of the scenario is published `lead_s` ahead of time with
header.stamp = episode start + t, so the controller switches exactly at that stamp (interface.py:
a setpoint takes effect at its stamp). The episode starts `start_delay_s` after the node's clock
first reads non-zero and `wait_for_subscribers` readers are matched; with use_sim_time that clock
is plant_sim's /clock (lockstep). The default lead sends the whole schedule at once (the reliable
depth-100 QoS keeps it): in lockstep a lead in simulated time would be a few ms of wall time and
the breakpoints could arrive after their stamps. The writer is transient local
(interface.SETPOINT_DURABILITY), so a reader that joins after the burst and asks for transient
local (`ros2 bag record` adapts to the offer, the live view) still gets the schedule; the
controller reads volatile and must be up before the start, hence the wait.

The tracking guard (quad_scenarios.tracking_guard): from the first breakpoint to the end of the
scenario the player compares each /attitude sample with the setpoint in effect at its stamp;
when an axis's error was beyond `guard_bound_deg` for more than `guard_hold_s` of the last
`guard_window_s`, the flight is stopped: the player logs why, calls `stop_service` (default the
bridge's `serial_bridge/arm` with false: the board stops the motors; a graph without it, e.g.
plant_sim, is told so in the log), publishes nothing more and exits with status 3.
"""
import bisect

from geometry_msgs.msg import Vector3Stamped
from quad_attitude_control import interface
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_srvs.srv import SetBool

from . import tracking_guard
from .scenario import load_scenario, ScenarioError

GUARD_EXIT_STATUS = 3


def _range(low, high, description):
    return ParameterDescriptor(description=description, floating_point_range=[
        FloatingPointRange(from_value=low, to_value=high)])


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
        self.declare_parameter('guard_bound_deg', tracking_guard.BOUND_DEG, _range(
            0.0, 180.0, 'Tracking guard: error bound per axis [deg] (0: no guard).'))
        self.declare_parameter('guard_hold_s', tracking_guard.HOLD_S, _range(
            0.0, 60.0, 'Tracking guard: time beyond the bound that stops the flight [s].'))
        self.declare_parameter('guard_window_s', tracking_guard.WINDOW_S, _range(
            0.02, 600.0, 'Tracking guard: the window that time is counted in [s].'))
        self.declare_parameter('stop_service', 'serial_bridge/arm', ParameterDescriptor(
            description='std_srvs/SetBool called with false when tracking is lost.'))
        self.scenario = load_scenario(self.get_parameter('scenario').value)
        self.changes = self.scenario.setpoint_changes()
        self.pub = self.create_publisher(
            Vector3Stamped, interface.SETPOINT_TOPIC,
            QoSProfile(depth=interface.SETPOINT_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy[interface.SETPOINT_DURABILITY.upper()]))
        self.start_ns = None
        self.next = 0
        self.finished = False
        self.lost = None                 # the guard's reason, once tracking is lost
        self._sent = ([], [])            # stamps [ns], setpoints of the breakpoints sent
        bound = self.get_parameter('guard_bound_deg').value
        self.guard = tracking_guard.TrackingGuard(
            bound, self.get_parameter('guard_hold_s').value,
            self.get_parameter('guard_window_s').value) if bound > 0 else None
        self.stop_client = self.create_client(SetBool,
                                              self.get_parameter('stop_service').value)
        self.stop_future = None
        if self.guard is not None:
            self.create_subscription(Imu, interface.ATTITUDE_TOPIC, self._on_attitude,
                                     qos_profile_sensor_data)
        self.create_timer(0.05, self._on_timer)

    def _on_attitude(self, msg):
        stamps, values = self._sent
        t = interface.stamp_to_ns(msg.header.stamp)
        if self.lost or self.finished or not stamps or t < stamps[0]:
            return
        r = values[bisect.bisect_right(stamps, t) - 1]
        q = msg.orientation
        reason = self.guard.update(t * 1e-9, r, interface.quaternion_to_euler(q.x, q.y, q.z, q.w))
        if reason:
            self._stop(reason)

    def _stop(self, reason):
        self.lost = reason
        self.next = len(self.changes)                # nothing more is published
        service = self.stop_client.srv_name
        if self.stop_client.service_is_ready():
            self.stop_future = self.stop_client.call_async(SetBool.Request(data=False))
            self.get_logger().error(f'{reason}: flight stopped ({service} false called)')
        else:
            self.get_logger().error(f'{reason}: flight stopped; {service} is not offered, '
                                    'stop the stand yourself')

    def _on_timer(self):
        if self.lost:
            return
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
            self._sent[0].append(stamp)
            self._sent[1].append(tuple(float(v) for v in r))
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
    status = 0
    try:
        while rclpy.ok() and not node.lost:
            rclpy.spin_once(node, timeout_sec=0.1)
        if node.lost:
            status = GUARD_EXIT_STATUS
            if node.stop_future is not None:
                rclpy.spin_until_future_complete(node, node.stop_future, timeout_sec=2.0)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if status:
        raise SystemExit(status)


if __name__ == '__main__':
    main()
