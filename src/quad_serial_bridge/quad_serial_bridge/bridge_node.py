"""
serial_bridge: the real stand (or the virtual Arduino) on the ROS graph, failing safe.

Publishes /attitude (sensor_msgs/Imu, sensor-data QoS) from the firmware's telemetry exactly
like plant_sim, forwards /esc_command (sensor_msgs/JointState, effort = pulse widths [us]) to
the board, offers ~/arm (std_srvs/SetBool) and ~/reset (std_srvs/Trigger: sends a SIM_RESET
frame, which puts a virtual Arduino's stand back at its initial state and which the firmware
ignores) and publishes /diagnostics at 1 Hz. The safety rules live in quad_serial_bridge.link
(pure); this module only moves bytes and messages.
The serial port is read in its own thread, so a port that vanishes or spews garbage never
blocks the executor; a missing port is logged once and retried every reconnect_period_s.
"""
import statistics
import threading
import time

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data, ReliabilityPolicy
from rcl_interfaces.msg import ParameterDescriptor, FloatingPointRange, SetParametersResult
import serial

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool, Trigger

from quad_attitude_control import interface as itf
from .link import LinkConfig, LinkSupervisor
from .stand_setup import StandSetup

# name: (default, low, high, unit, description) -- the one place the parameters are declared.
FLOAT_PARAMS = {
    'telemetry_timeout_s': (0.1, 0.02, 2.0, 's', 'Telemetry older than this is stale.'),
    'command_timeout_s': (0.1, 0.02, 2.0, 's', '/esc_command older than this: stop, disarm.'),
    'reconnect_period_s': (0.5, 0.05, 10.0, 's', 'Retry period of a missing serial port.'),
    'arm_timeout_s': (0.5, 0.05, 5.0, 's', 'How long ~/arm waits for the firmware to confirm.'),
    'esc_min_us': (1000.0, 800.0, 2200.0, 'us', 'Lowest pulse width sent.'),
    'esc_max_us': (2000.0, 800.0, 2200.0, 'us', 'Highest pulse width sent.'),
    'esc_stop_us': (1000.0, 800.0, 2200.0, 'us', 'The stop pulse width.'),
    'arm_max_tilt_rad': (0.5236, 0.0, 1.0, 'rad', 'Arming needs |roll|, |pitch| below this.'),
}
FRAME_TIME_S = 33 * 10 / 115200.0   # a telemetry frame on the wire; subtracted from the stamp


class SerialBridge(StandSetup, Node):
    """The /serial_bridge node."""

    def __init__(self):
        """Declare parameters, create the topics, service and timers, start the port thread."""
        super().__init__('serial_bridge')
        self.declare_parameter('port', '/dev/ttyACM0', ParameterDescriptor(
            description='Serial port of the stand (the virtual Arduino prints or links its own).'))
        self.declare_parameter('baud', 115200, ParameterDescriptor(
            description='Baud rate [bit/s]; the firmware runs at 115200.'))
        for name, (default, low, high, unit, text) in FLOAT_PARAMS.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                description=f'{text} [{unit}]', floating_point_range=[
                    FloatingPointRange(from_value=low, to_value=high)]))
        self.add_on_set_parameters_callback(self._check_params)
        p = {n: self.get_parameter(n).value for n in FLOAT_PARAMS}
        self.port_name = self.get_parameter('port').value
        self.baud = int(self.get_parameter('baud').value)
        self.reconnect_period_s = p['reconnect_period_s']
        self.arm_timeout_s = p['arm_timeout_s']
        self.link = LinkSupervisor(LinkConfig(
            p['telemetry_timeout_s'], p['command_timeout_s'], p['esc_min_us'], p['esc_max_us'],
            p['esc_stop_us'], p['arm_max_tilt_rad']))
        self.lock = threading.Lock()
        self.ser = None
        self.graph_latency_ms = []
        group = ReentrantCallbackGroup()
        self.pub = self.create_publisher(Imu, itf.ATTITUDE_TOPIC, qos_profile_sensor_data)
        self.diag_pub = self.create_publisher(DiagnosticArray, itf.DIAGNOSTICS_TOPIC, 10)
        reliable = QoSProfile(depth=itf.ESC_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointState, itf.ESC_TOPIC, self._on_esc, reliable,
                                 callback_group=group)
        self.create_service(SetBool, '~/arm', self._on_arm, callback_group=group)
        self.create_service(Trigger, '~/reset', self._on_reset, callback_group=group)
        self.create_timer(0.01, self._tick, callback_group=group)
        self.create_timer(1.0, self._publish_diagnostics, callback_group=group)
        self._init_setup(group)     # ESC / IMU calibration, motor test, esc_applied, battery
        self._running = True
        self._thread = threading.Thread(target=self._serial_loop, daemon=True)
        self._thread.start()

    def _check_params(self, params):
        for prm in params:
            if prm.name in ('port', 'baud'):
                return SetParametersResult(
                    successful=False, reason=f'{prm.name} is read at start: restart the node.')
        return SetParametersResult(successful=True)

    # ---- serial port thread ---------------------------------------------------------------
    def _serial_loop(self):
        missing_logged = False
        while self._running:
            if self.ser is None:
                try:
                    ser = serial.Serial(self.port_name, self.baud, timeout=0.01)
                    ser.reset_input_buffer()
                except (serial.SerialException, OSError, ValueError):
                    if not missing_logged:
                        self.get_logger().error(
                            f"Serial port '{self.port_name}' is missing: connect the stand or "
                            f"start virtual_arduino (retrying every {self.reconnect_period_s} s).")
                        missing_logged = True
                    time.sleep(self.reconnect_period_s)
                    continue
                with self.lock:
                    self.ser = ser
                    self.link.port_opened(time.monotonic())
                missing_logged = False
                self.get_logger().info(f"Serial port '{self.port_name}' open; disarmed.")
            try:
                data = self.ser.read(max(1, self.ser.in_waiting))
            except (serial.SerialException, OSError, TypeError):
                self._lose_port('read failed')
                continue
            if data:
                now = time.monotonic()
                with self.lock:
                    was_armed = self.link.armed
                    telemetry = self.link.receive(data, now)
                    reason = self.link.disarm_reason if was_armed and not self.link.armed \
                        else None
                if reason:
                    # The firmware's own watchdog (or a HELLO) disarmed: say so, as _tick does.
                    self.get_logger().warning(f'Disarmed: {reason}; motors at the stop pulse. '
                                              'Call ~/arm to re-arm.')
                for msg in telemetry:
                    self._publish_attitude(msg)

    def _lose_port(self, why):
        with self.lock:
            ser, self.ser = self.ser, None
            self.link.port_lost()
        try:
            ser.close()
        except Exception:   # noqa: B902 -- closing a dead port may fail in any way
            pass
        self.get_logger().warning(f"Serial port '{self.port_name}' lost ({why}): disarmed; "
                                  'reconnecting, re-arming is explicit.')

    def _write(self, frame):
        """Write a frame under the lock (held by the caller)."""
        if frame is None or self.ser is None:
            return False
        try:
            self.ser.write(frame)
            return True
        except (serial.SerialException, OSError):
            return False

    # ---- ROS side ------------------------------------------------------------------------------
    def _publish_attitude(self, t):
        msg = Imu()
        stamp_ns = self.get_clock().now().nanoseconds - int(FRAME_TIME_S * 1e9)
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.header.frame_id = itf.FRAME_ID
        o = msg.orientation
        o.x, o.y, o.z, o.w = itf.euler_to_quaternion(t.roll, t.pitch, t.yaw)
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = t.p, t.q, t.r
        msg.linear_acceleration_covariance[0] = -1.0
        self.pub.publish(msg)
        self._publish_applied(t, msg.header.stamp)

    def _on_esc(self, msg):
        if len(msg.effort) != 4:
            self.get_logger().warning('/esc_command needs 4 efforts (esc1..esc4) [us]; ignored.',
                                      throttle_duration_sec=5.0)
            return
        now_ns = self.get_clock().now().nanoseconds
        stamp_ns = itf.stamp_to_ns(msg.header.stamp)
        if stamp_ns:
            self.graph_latency_ms.append((now_ns - stamp_ns) * 1e-6)
            del self.graph_latency_ms[:-500]
        with self.lock:
            ok = self._write(self.link.esc_command(tuple(msg.effort), time.monotonic()))
        if not ok and self.link.armed:
            self._lose_port('write failed')

    def _tick(self):
        with self.lock:
            was_armed = self.link.armed
            frame, reason = self.link.tick(time.monotonic())
            self._write(frame)
        if reason and was_armed:
            self.get_logger().warning(f'Disarmed: {reason}; motors at the stop pulse. '
                                      'Call ~/arm to re-arm.')

    def _on_arm(self, request, response):
        with self.lock:
            if not request.data:
                self.link.disarm()
                ok, reason = True, 'disarmed'
            else:
                ok, reason = self.link.request_arm(time.monotonic())
        if ok and request.data and not self.link.armed:
            # One executor thread: _tick cannot run while this waits, so send the arming edge
            # (and its 10 ms repeats) here; the serial thread sees the firmware confirm it.
            deadline = time.monotonic() + self.arm_timeout_s
            while time.monotonic() < deadline and self.link.arming:
                with self.lock:
                    self._write(self.link.tick(time.monotonic())[0])
                time.sleep(0.01)
            ok = self.link.armed
            reason = 'armed' if ok else f'the firmware did not arm: {self.link.disarm_reason}' \
                if not self.link.arming else 'the firmware did not confirm the arming in time'
            with self.lock:
                if not ok:
                    self.link.disarm('arming not confirmed')
        response.success, response.message = ok, reason
        self.get_logger().info(f"~/arm {request.data}: {'ok' if ok else 'refused'} ({reason})")
        return response

    def _on_reset(self, request, response):
        """Send SIM_RESET: a virtual Arduino resets its stand, a real board ignores it."""
        with self.lock:
            ok = self._write(self.link.sim_reset())
        response.success = ok
        response.message = ('SIM_RESET sent: a virtual Arduino resets its simulated stand, a '
                            'real board ignores it (arming state unchanged)' if ok else
                            'the serial port is not open: nothing to reset')
        return response

    def _publish_diagnostics(self):
        now = time.monotonic()
        with self.lock:
            values = self.link.counters(now)
        lat = self.graph_latency_ms
        values['attitude_to_esc_ms_median'] = '%.2f' % statistics.median(lat) if lat else 'nan'
        values['port'] = self.port_name
        status = DiagnosticStatus(name='serial_bridge: link', hardware_id=self.port_name)
        state = values['link_state']
        status.level = DiagnosticStatus.OK if state == 'up' else (
            DiagnosticStatus.WARN if state == 'waiting' else DiagnosticStatus.ERROR)
        status.message = f"link {state}, {'armed' if self.link.armed else 'disarmed'}"
        battery_low = self._publish_battery()
        if values.get('kill_latched') == 'True':
            status.level = DiagnosticStatus.ERROR
            status.message += ', kill input latched'
        elif battery_low and status.level == DiagnosticStatus.OK:
            status.level = DiagnosticStatus.WARN
            status.message += f", battery low ({values.get('battery_v')} V)"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    def stop(self):
        """Send the stop pulse disarmed, stop the port thread and close the port."""
        self._running = False
        with self.lock:
            self.link.disarm('node shutting down')
            self._write(self.link.tick(time.monotonic())[0])
        self._thread.join(timeout=1.0)
        if self.ser is not None:
            self.ser.close()


def main(args=None):
    """Run the node until Ctrl-C."""
    rclpy.init(args=args)
    node = SerialBridge()
    # One thread: the MultiThreadedExecutor cost ~30-50 % of a core at 50 Hz and let the 10 ms
    # timer and /esc_command wait up to ~110 ms on a loaded 2-core machine (longer than the
    # firmware's 100 ms watchdog); the serial port keeps its own thread.
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.stop()
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == '__main__':
    main()
