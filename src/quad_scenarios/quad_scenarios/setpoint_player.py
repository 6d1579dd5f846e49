"""
The setpoint_player node: plays a scenario's setpoint schedule on /attitude_setpoint.

Each breakpoint (t, r) of the scenario is published `lead_s` ahead of time with
header.stamp = episode start + t, so the controller switches exactly at that stamp (interface.py:
a setpoint takes effect at its stamp). The episode starts `start_delay_s` after the node's clock
first reads non-zero (with use_sim_time that clock is plant_sim's /clock: lockstep) and the
readers it waits for are matched. The default lead sends the whole schedule at once (the
reliable depth-100 QoS keeps it): in lockstep a lead in simulated time would be a few ms of wall
time and the breakpoints could arrive after their stamps.

Who must be matched first: the writer is transient local (interface.SETPOINT_DURABILITY), so a
reader that joins after the burst and asks for transient local (`ros2 bag record` adapts to the
offer, the live view) still gets the schedule; the controller reads volatile and gets only what
is sent after it matched. So the player waits until a reader owned by each node of
`wait_for_nodes` (default `attitude_controller`, resolved in the player's namespace:
/stand2/attitude_controller for a player in /stand2) is matched, whatever else is (a recorder
matched first once started the burst without the controller: a level "identification" flight),
and until at least `wait_for_subscribers` readers are matched (default 1; kept for callers that
count readers). `wait_for_nodes:=''` waits for no node (the count alone). While it waits it
logs what it waits for and which readers it sees (after 2 s, then every 10 s); with
`wait_timeout_s` > 0 it gives up after that long (wall time) with that line as an error and exit
status 4. (The other cure, a transient-local controller reader, was not taken: it would not
match a volatile writer (rqt's publisher, `ros2 topic pub --qos-durability volatile`, a user's
node), and it would take the last 100 setpoints of every matched writer's history, earlier
episodes of a GraphSession included, as if they were current.)

The tracking guard (quad_scenarios.tracking_guard): from the first breakpoint to the end of the
scenario the player compares each /attitude sample with the setpoint in effect at its stamp;
when an axis's error was beyond `guard_bound_deg` for more than `guard_hold_s` of the last
`guard_window_s`, the flight is stopped: the player logs why, calls `stop_service` (default the
bridge's `serial_bridge/arm` with false: the board stops the motors; a graph without it, e.g.
plant_sim, is told so in the log), publishes nothing more and exits with status 3.
"""
import bisect
import time

from geometry_msgs.msg import Vector3Stamped
from quad_attitude_control import interface
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_srvs.srv import SetBool

from . import start_gate, tracking_guard
from .scenario import load_scenario, ScenarioError

GUARD_EXIT_STATUS = 3
WAIT_EXIT_STATUS = 4
WAIT_LOG_FIRST_S = 2.0      # discovery of readers already running takes ~1 s: no line then
WAIT_LOG_PERIOD_S = 10.0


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
            description='Start the episode only once at least this many readers of '
                        '/attitude_setpoint are matched.'))
        self.declare_parameter('wait_for_nodes', ['attitude_controller'], ParameterDescriptor(
            description='Start the episode only once a reader of /attitude_setpoint owned by '
                        'each of these nodes is matched (relative names: in the player\'s '
                        "namespace; '' for none).", dynamic_typing=True))
        self.declare_parameter('wait_timeout_s', 0.0, _range(
            0.0, 86400.0, 'Give up waiting for the readers after this long, exit status 4 '
                          '[s, wall time] (0: wait as long as it takes).'))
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
        self.wait_nodes = [start_gate.resolve(n, self.get_namespace()) for n in
                           start_gate.node_list(self.get_parameter('wait_for_nodes').value)]
        self.gave_up = None              # why the wait ended without a start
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
        self._wait_since = time.monotonic()
        self._wait_logged = None         # when the last waiting line was logged (monotonic)
        # The start waits in wall time: with use_sim_time the node's clock may not run before
        # the controller does (lockstep), and a waiting line must still be logged.
        self._gate = self.create_timer(0.05, self._on_gate,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))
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

    def _readers(self):
        """Return the graph's readers of the setpoint topic as start_gate takes them."""
        readers = []
        for info in self.get_subscriptions_info_by_topic(self.pub.topic_name):
            if info.topic_type != 'geometry_msgs/msg/Vector3Stamped':
                continue
            readers.append(start_gate.qualified(info.node_name, info.node_namespace))
        return readers

    def _on_gate(self):
        """Start the episode once the clock runs and the readers waited for are matched."""
        if self.start_ns is not None or self.lost or self.gave_up:
            return
        now = self.get_clock().now().nanoseconds
        readers = self._readers()
        matched = self.pub.get_subscription_count()
        waiting = start_gate.waiting_for(self.pub.topic_name, self.wait_nodes, readers, matched,
                                         self.get_parameter('wait_for_subscribers').value)
        if now == 0:                                 # sim time not received yet
            waiting = '; '.join(w for w in ('/clock (use_sim_time)', waiting) if w)
        if waiting:
            self._log_wait(waiting, readers, matched)
            return
        self._gate.cancel()
        self.start_ns = now + int(self.get_parameter('start_delay_s').value * 1e9)
        self.get_logger().info(f"playing scenario '{self.scenario.name}' "
                               f'({self.scenario.duration_s:g} s) from t = '
                               f'{self.start_ns / 1e9:.3f} s; readers of {self.pub.topic_name}: '
                               f'{start_gate.readers_line(readers, matched)}')
        self._on_timer()

    def _log_wait(self, waiting, readers, matched):
        mono = time.monotonic()
        waited = mono - self._wait_since
        timeout = self.get_parameter('wait_timeout_s').value
        line = (f"scenario '{self.scenario.name}' not started: waiting for {waiting} "
                f'(wait_for_nodes, wait_for_subscribers); readers now: '
                f'{start_gate.readers_line(readers, matched)}')
        if timeout > 0 and waited >= timeout:
            self.gave_up = f'gave up after {timeout:g} s (wait_timeout_s): {line}'
            self.get_logger().error(self.gave_up)
        elif waited >= WAIT_LOG_FIRST_S and (self._wait_logged is None
                                             or mono - self._wait_logged >= WAIT_LOG_PERIOD_S):
            self._wait_logged = mono
            self.get_logger().info(f'{line}; {waited:.0f} s so far')

    def _on_timer(self):
        if self.lost:
            return
        now = self.get_clock().now().nanoseconds
        if self.start_ns is None:
            return                                   # _on_gate starts the episode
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
        while rclpy.ok() and not node.lost and not node.gave_up:
            rclpy.spin_once(node, timeout_sec=0.1)
        if node.gave_up:
            status = WAIT_EXIT_STATUS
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
