"""
serial_bridge: the real stand (or the virtual Arduino) on the ROS graph, failing safe.

Publishes /attitude (sensor_msgs/Imu, sensor-data QoS) from the firmware's telemetry exactly
like plant_sim, forwards /esc_command (sensor_msgs/JointState, effort = pulse widths [us],
taken by joint name esc1..esc4; a bad one is a fault that stops every motor, command_check.py)
to the board, offers ~/arm (std_srvs/SetBool; it waits for the firmware's confirmation as a
coroutine, so /esc_command keeps flowing) and ~/reset (std_srvs/Trigger: sends a SIM_RESET
frame, which puts a virtual Arduino's stand back at its initial state and which the firmware
ignores) and publishes /diagnostics at 1 Hz. The safety rules live in quad_serial_bridge.link
(pure); this module only moves bytes and messages.
The serial port is read in its own thread, so a port that vanishes or spews garbage never
blocks the executor; a missing port is logged once and retried every reconnect_period_s.
The timeouts, keepalives and resends run in a third thread that sleeps until the supervisor's
next deadline (LinkSupervisor.next_deadline), not on an executor timer: a busy executor (a
burst of messages, a garbage collection, a slow log) cannot delay the stop pulse. An exception
in the tick or serial thread does not end it: it stops the motors (stop frame, disarmed,
latched), is logged, counted and reported (/diagnostics ERROR, `internal_fault`), and the
thread goes on. QUAD_BRIDGE_FAULT_FILE=PATH (tests only, unset by default): when the file PATH
holds 'tick' or 'serial', that thread raises once and the file is removed.
Parameter changes are checked (ranges, esc_stop_us <= esc_min_us < esc_max_us) and take
effect at once: the next frame obeys new limits; port and baud are fixed at start.
The "before propellers spin" services (ESC and IMU calibration, motor test), the esc_applied
and battery topics and their parameters are the StandSetup mixin's (stand_setup.py).
"""
import gc
import os
import statistics
import sys
import threading
import time
import traceback

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data, ReliabilityPolicy
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import serial

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool, Trigger

from quad_attitude_control import interface as itf
from quad_attitude_control.command_check import by_name
from quad_attitude_control.param_names import NamedParameterErrors
from quad_attitude_control.spinning import set_realtime_priority
from .clock_map import ClockMap
from .link import LinkConfig, LinkSupervisor
from .loop_timing import GcPauses, Window
from .protocol import BoardClock
from .stand_setup import StandSetup

# name: (default, low, high, unit, description) -- the one place the parameters are declared.
FLOAT_PARAMS = {
    'telemetry_timeout_s': (0.1, 0.05, 2.0, 's',
                            'The stop pulse at most this long after the last good telemetry.'),
    'command_timeout_s': (0.1, 0.05, 2.0, 's',
                          'The stop pulse at most this long after the last /esc_command.'),
    'reconnect_period_s': (0.5, 0.05, 10.0, 's', 'Retry period of a missing serial port.'),
    'arm_timeout_s': (0.5, 0.05, 5.0, 's', 'How long ~/arm waits for the firmware to confirm.'),
    # The board outputs 1000-2000 us armed (and 1000 us disarmed): a limit outside that would
    # be sent but not applied, so the ranges are the board's (issue 23 item 8).
    'esc_min_us': (1000.0, 1000.0, 2000.0, 'us', 'Lowest pulse width sent.'),
    'esc_max_us': (2000.0, 1000.0, 2000.0, 'us', 'Highest pulse width sent.'),
    'esc_stop_us': (1000.0, 1000.0, 1100.0, 'us',
                    'The stop pulse width (<= esc_min_us; the firmware arms at <= 1100 us).'),
    'arm_max_tilt_rad': (0.5236, 0.0, 1.0, 'rad', 'Arming needs |roll|, |pitch| below this.'),
    'battery_land_grace_s': (5.0, 0.0, 60.0, 's',
                             'Armed, a battery below battery_min_v lands the stand (ramp-down, '
                             'then disarm) after this long; the warning comes at once.'),
}
SWITCH_INTERVAL_S = 0.0005            # the interpreter's thread switch interval (default 5 ms)
FRAME_TIME_S = 33 * 10 / 115200.0   # a telemetry frame on the wire; subtracted from the stamp
FAULT_PAUSE_S = 0.01   # after an exception in the tick or serial thread


def _limits_problem(p):
    """Return why the float parameters `p` do not fit together (None if they do)."""
    if not p['esc_min_us'] < p['esc_max_us']:
        return (f"esc_min_us ({p['esc_min_us']:g}) must be below esc_max_us "
                f"({p['esc_max_us']:g}).")
    if p['esc_stop_us'] > p['esc_min_us']:
        return (f"esc_stop_us ({p['esc_stop_us']:g}) must not exceed esc_min_us "
                f"({p['esc_min_us']:g}): the stop pulse is the lowest one sent.")
    return None


def _link_config(p, battery_min_v=0.0):
    """Return the LinkConfig of the float parameters `p` (battery_min_v: stand_setup's)."""
    return LinkConfig(p['telemetry_timeout_s'], p['command_timeout_s'], p['esc_min_us'],
                      p['esc_max_us'], p['esc_stop_us'], p['arm_max_tilt_rad'],
                      battery_min_v, p['battery_land_grace_s'])


class SerialBridge(NamedParameterErrors, StandSetup, Node):
    """The /serial_bridge node."""

    def __init__(self):
        """Declare parameters, create the topics, service and timers, start the port thread."""
        super().__init__('serial_bridge')
        self.declare_parameter('port', '/dev/ttyACM0', ParameterDescriptor(
            description='Serial port of the stand (the virtual Arduino prints or links its own).'))
        self.declare_parameter('baud', 115200, ParameterDescriptor(
            description='Baud rate [bit/s]; the firmware runs at 115200.',
            integer_range=[IntegerRange(from_value=300, to_value=2_000_000, step=1)]))
        for name, (default, low, high, unit, text) in FLOAT_PARAMS.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                description=f'{text} [{unit}]', floating_point_range=[
                    FloatingPointRange(from_value=low, to_value=high)]))
        self.add_on_set_parameters_callback(self._check_params)
        self.add_post_set_parameters_callback(self._apply_params)
        p = {n: self.get_parameter(n).value for n in FLOAT_PARAMS}
        reason = _limits_problem(p)
        if reason:
            raise ValueError(reason)
        self.port_name = self.get_parameter('port').value
        self.baud = int(self.get_parameter('baud').value)
        self.reconnect_period_s = p['reconnect_period_s']
        self.arm_timeout_s = p['arm_timeout_s']
        self.link = LinkSupervisor(_link_config(p))
        self.lock = threading.Lock()
        self.ser = None
        self.graph_latency_ms = []
        self.tick_late = Window()       # the tick thread's wake-up after its deadline [ms]
        self.write_ms = Window()        # one port write [ms]
        self.gc_pauses = GcPauses()
        # On simulated time the board's clock is the simulation's (fil_board publishes it on
        # /clock): the frame's own t_us stamps /attitude exactly. The receipt time on /clock
        # carries the clock's delivery lag in wall time (stamps 2-40 ms apart, not 20; issue 24).
        # On wall time the board's clock, mapped onto the host's (clock_map), stamps it too: the
        # receipt time gave a batch of queued frames one stamp (issue 26).
        self._board_stamps = bool(self.get_parameter('use_sim_time').value)
        self._board_clock = BoardClock()
        self._clock_map = ClockMap()
        group = ReentrantCallbackGroup()
        self.pub = self.create_publisher(Imu, itf.ATTITUDE_TOPIC, qos_profile_sensor_data)
        self.diag_pub = self.create_publisher(DiagnosticArray, itf.DIAGNOSTICS_TOPIC, 10)
        reliable = QoSProfile(depth=itf.ESC_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointState, itf.ESC_TOPIC, self._on_esc, reliable,
                                 callback_group=group)
        self.create_service(SetBool, '~/arm', self._on_arm, callback_group=group)
        self.create_service(Trigger, '~/reset', self._on_reset, callback_group=group)
        self.create_timer(1.0, self._publish_diagnostics, callback_group=group)
        self._init_setup(group)     # ESC / IMU calibration, motor test, esc_applied, battery
        self._running = True
        # Tests only (off when unset): a file whose text is 'tick' or 'serial' raises an
        # exception once in that thread (test/test_thread_faults.py).
        self._fault_file = os.environ.get('QUAD_BRIDGE_FAULT_FILE') or None
        self._wake = threading.Event()
        self._thread = threading.Thread(target=self._serial_loop, daemon=True)
        self._thread.start()
        self._tick_thread = threading.Thread(target=self._tick_loop, daemon=True)
        self._tick_thread.start()

    def _check_params(self, params):
        p = {n: self.get_parameter(n).value for n in FLOAT_PARAMS}
        for prm in params:
            if prm.name in ('port', 'baud'):
                return SetParametersResult(
                    successful=False, reason=f'{prm.name} is read at start: restart the node.')
            if prm.name in FLOAT_PARAMS:
                p[prm.name] = prm.value
        reason = _limits_problem(p)
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def _apply_params(self, params):
        """Take accepted changes at once: the next frame and the next check obey them."""
        if not any(prm.name in FLOAT_PARAMS for prm in params):
            return
        p = {n: self.get_parameter(n).value for n in FLOAT_PARAMS}
        with self.lock:
            # battery_min_v is stand_setup's parameter: keep it.
            self.link.configure(_link_config(p, self.link.config.battery_min_v))
            self.reconnect_period_s = p['reconnect_period_s']
            self.arm_timeout_s = p['arm_timeout_s']
        self._wake.set()        # the deadlines may be earlier now
        changed = ', '.join(f'{prm.name} = {prm.value:g}' for prm in params
                            if prm.name in FLOAT_PARAMS)
        self.get_logger().info(f'applied {changed}')

    # ---- serial port thread ---------------------------------------------------------------
    def _serial_loop(self):
        self._missing_logged = False
        while self._running:
            try:
                self._serial_step()
            except Exception as exc:    # noqa: B902 -- nothing may end the reader (see _tick_loop)
                self._thread_fault('serial', exc)

    def _serial_step(self):
        """Open the port if needed, read what came and feed it to the link supervisor."""
        if self.ser is None:
            try:
                ser = serial.Serial(self.port_name, self.baud, timeout=0.01)
                ser.reset_input_buffer()
            except (serial.SerialException, OSError, ValueError):
                if not self._missing_logged:
                    self.get_logger().error(
                        f"Serial port '{self.port_name}' is missing: connect the stand or "
                        f"start virtual_arduino (retrying every {self.reconnect_period_s} s).")
                    self._missing_logged = True
                time.sleep(self.reconnect_period_s)
                return
            with self.lock:
                self.ser = ser
                self.link.port_opened(time.monotonic())
            self._board_clock, self._clock_map = BoardClock(), ClockMap()   # maybe a new board
            self._missing_logged = False
            self.get_logger().info(f"Serial port '{self.port_name}' open; disarmed.")
        try:
            data = self.ser.read(max(1, self.ser.in_waiting))
        except (serial.SerialException, OSError, TypeError):
            self._lose_port('read failed')
            return
        if data:
            self._injected_fault('serial')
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
            for msg, stamp_ns in zip(telemetry, self._sample_stamps(telemetry)):
                self._publish_attitude(msg, stamp_ns)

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
        """Write a frame under the lock (held by the caller); False only when writing failed."""
        if frame is None:
            return True         # nothing to write (e.g. /esc_command during a motor test)
        if self.ser is None:
            return False
        try:
            t0 = time.perf_counter()
            self.ser.write(frame)
            self.write_ms.add((time.perf_counter() - t0) * 1e3)
            return True
        except (serial.SerialException, OSError):
            return False

    # ---- ROS side ------------------------------------------------------------------------------
    def _sample_stamps(self, telemetry):
        """Return the sample time [ns] of each frame of one read (all observed first)."""
        board = [self._board_clock.stamp_ns(t.t_us) for t in telemetry]
        if self._board_stamps:
            return board
        now_ns = self.get_clock().now().nanoseconds
        for board_ns in board:
            self._clock_map.observe(board_ns, now_ns, int(FRAME_TIME_S * 1e9))
        return [self._clock_map.stamp_ns(board_ns) for board_ns in board]

    def _publish_attitude(self, t, stamp_ns):
        msg = Imu()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.header.frame_id = itf.FRAME_ID
        o = msg.orientation
        o.x, o.y, o.z, o.w = itf.euler_to_quaternion(t.roll, t.pitch, t.yaw)
        # The board's gyro reads body rates; the topic carries the Euler rates the controller's
        # e-dot takes (interface.py): at 15 deg of roll a pitch edge is a yaw-rate spike of
        # 0.26 x the pitch rate otherwise (issue 24: the nonlinear FOPIDs limit-cycled in yaw).
        w = msg.angular_velocity
        w.x, w.y, w.z = itf.body_to_euler_rates(t.roll, t.pitch, t.p, t.q, t.r)
        msg.linear_acceleration_covariance[0] = -1.0
        self.pub.publish(msg)
        self._publish_applied(t, msg.header.stamp)

    def _log_notices(self):
        """Log what the link supervisor has to say (battery in flight) and publish it now."""
        with self.lock:
            notices = self.link.take_notices()
        for level, text in notices:
            # (one call site per severity: rclpy refuses to change it between calls)
            if level == 'error':
                self.get_logger().error(text)
            else:
                self.get_logger().warning(text)
        if notices:
            self._publish_diagnostics()

    def _on_esc(self, msg):
        """Fly one /esc_command, taken by joint name; a bad one stops the motors (a fault)."""
        now_ns = self.get_clock().now().nanoseconds
        stamp_ns = itf.stamp_to_ns(msg.header.stamp)
        if stamp_ns:
            self.graph_latency_ms.append((now_ns - stamp_ns) * 1e-6)
            del self.graph_latency_ms[:-500]
        esc, problem = by_name(msg.name, msg.effort)
        with self.lock:
            was_armed = self.link.armed or self.link.arming
            now = time.monotonic()
            frame = self.link.command_fault(problem, now) if problem else \
                self.link.esc_command(esc, now)
            ok = self._write(frame)
            fault = self.link.esc_refused
        if fault:
            self._report_fault(was_armed)
        elif not ok and self.link.armed:
            self._lose_port('write failed')

    def _report_fault(self, was_armed):
        """Log an /esc_command fault (at once when it stopped the motors) and publish it."""
        reason = self.link.esc_fault
        if was_armed:
            self.get_logger().error(f'/esc_command fault: {reason}. All motors stopped, '
                                    'disarmed: fix the controller, then call ~/arm.')
            self._publish_diagnostics()
        else:
            self.get_logger().error(f'/esc_command refused: {reason} (disarmed: arming is '
                                    'refused until a valid command follows).',
                                    throttle_duration_sec=2.0)

    def _tick_loop(self):
        """Run `_tick` at the supervisor's deadlines (timeouts, keepalive, resend, arming)."""
        while self._running:
            try:
                self._tick_when_due()
            except Exception as exc:    # noqa: B902 -- any exception: the thread must go on
                # This thread is the bridge's stop pulse: were it to end, nothing but the
                # board's own watchdog would stop the motors (a logging call once ended it).
                self._thread_fault('tick', exc)

    def _tick_when_due(self):
        with self.lock:
            deadline = self.link.next_deadline(time.monotonic())
        delay = deadline - time.monotonic()
        if delay > 0.0:
            self._wake.wait(delay)
            self._wake.clear()
        late = time.monotonic() - deadline
        if late > 0.0:
            self.tick_late.add(late * 1e3)
        if self._running:
            self._tick()

    def _tick(self):
        with self.lock:
            self._injected_fault('tick')
            was_armed = self.link.armed
            frame, reason = self.link.tick(time.monotonic())
            self._write(frame)
        if reason and was_armed:
            self.get_logger().warning(f'Disarmed: {reason}; motors at the stop pulse. '
                                      'Call ~/arm to re-arm.')
        self._log_notices()

    def _thread_fault(self, where, exc):
        """Stop every motor (latched) after an exception in the tick or serial thread; say so."""
        reason = f'{where} thread: {type(exc).__name__}: {exc}'
        with self.lock:
            self._write(self.link.thread_fault(reason, time.monotonic()))
        self._wake.set()
        try:        # (the log or the publisher may be what failed: the stop frame went first)
            self.get_logger().error(
                f'Internal fault in the {reason}. All motors stopped, disarmed; the bridge goes '
                f'on (call ~/arm to re-arm).\n{traceback.format_exc()}',
                throttle_duration_sec=1.0)
            self._publish_diagnostics()
        except Exception:   # noqa: B902 -- counted and in /diagnostics; the thread goes on
            pass
        time.sleep(FAULT_PAUSE_S)   # a fault that repeats: stop frames at ~100 Hz, not a spin

    def _injected_fault(self, where):
        """Raise in thread `where` once the QUAD_BRIDGE_FAULT_FILE file names it (tests only)."""
        path = self._fault_file
        if path is None or not os.path.exists(path):
            return
        with open(path) as f:
            if f.read().strip() != where:
                return
        os.remove(path)
        raise RuntimeError(f'fault injected through QUAD_BRIDGE_FAULT_FILE ({where})')

    async def _on_arm(self, request, response):
        # A coroutine (issue 23 item 6): while it waits for the firmware's confirmation the
        # executor goes on serving /esc_command, so the command stays fresh.
        with self.lock:
            if not request.data:
                self.link.disarm()
                ok, reason = True, 'disarmed'
            else:
                ok, reason = self.link.request_arm(time.monotonic())
        if ok and request.data and not self.link.armed:
            # The tick thread sends the arming edge (and its 10 ms repeats); the serial thread
            # sees the firmware confirm it.
            self._wake.set()
            ok, reason = await self._arming_result(time.monotonic() + self.arm_timeout_s)
        response.success, response.message = ok, reason
        self.get_logger().info(f"~/arm {request.data}: {'ok' if ok else 'refused'} ({reason})")
        return response

    async def _arming_result(self, deadline):
        """Wait (without blocking the executor) for the arming; return (ok, sentence)."""
        while self.link.arming and time.monotonic() < deadline:
            await self._sleep(0.005)
        with self.lock:
            if self.link.armed:
                return True, 'armed'
            if self.link.arming:
                self.link.disarm('arming not confirmed')
                return False, ('the firmware did not confirm the arming within %.2f s '
                               '(arm_timeout_s)' % self.arm_timeout_s)
            return False, f'arming stopped: {self.link.disarm_reason}'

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
        values['attitude_to_esc_ms_max'] = '%.2f' % max(lat) if lat else 'nan'
        values['tick_late_ms_p99'] = self.tick_late.p99()
        values['tick_late_ms_max'] = self.tick_late.max()
        values['write_ms_max'] = self.write_ms.max()
        values['gc_pause_ms_max'] = self.gc_pauses.window.max()
        values['gc_collections'] = str(self.gc_pauses.collections)
        values['gc_pause_ms_max_by_generation'] = ' '.join(
            w.max() for w in self.gc_pauses.by_generation)
        values['gc_count'] = ' '.join(str(c) for c in gc.get_count())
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
        if values['esc_command_fault'] != 'none':
            status.level = DiagnosticStatus.ERROR
            status.message += f", /esc_command fault: {values['esc_command_fault']}"
        if values['internal_fault'] != 'none':
            status.level = DiagnosticStatus.ERROR
            status.message += f", internal fault: {values['internal_fault']}"
        if values['battery_failsafe'] not in ('off', 'ok'):
            status.level = max(status.level, DiagnosticStatus.WARN)
            status.message += (f", battery below battery_min_v in flight "
                               f"({values['battery_failsafe']})")
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)

    def stop(self):
        """Send the stop pulse disarmed, stop the port thread and close the port."""
        self._running = False
        self._wake.set()
        self._tick_thread.join(timeout=1.0)
        with self.lock:
            self.link.disarm('node shutting down')
            self._write(self.link.stop_frame(time.monotonic()))
        self._thread.join(timeout=1.0)
        if self.ser is not None:
            self.ser.close()


def _realtime_priority(node):
    """QUAD_RT_PRIORITY=N (1-99): every thread of the bridge on SCHED_FIFO N, as the graph."""
    value = os.environ.get('QUAD_RT_PRIORITY', '').strip()
    if not value:
        return
    try:
        reason = set_realtime_priority(int(value))
    except ValueError:
        reason = f'QUAD_RT_PRIORITY must be an integer 1-99, got {value!r}.'
    if reason:
        node.get_logger().warning(reason)
    else:
        node.get_logger().info(f'SCHED_FIFO priority {value} on every thread')


def main(args=None):
    """Run the node until Ctrl-C."""
    # A thread holding the interpreter hands it over after at most this switch interval
    # (default 5 ms), so the tick thread never waits longer than that for it. In the runs here
    # that made no measurable difference (tick lateness p99 4.9-7.1 ms before, 5.4-6.2 after,
    # two busy processes on a machine loaded by other jobs): the lateness is the CPU
    # scheduler's, ~0.3-0.5 ms with QUAD_RT_PRIORITY=10 (docs/serial_protocol.md).
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    rclpy.init(args=args)
    try:
        node = SerialBridge()
    except (ValueError, InvalidParameterValueException) as exc:
        print(f'serial_bridge: {exc}', flush=True)
        rclpy.try_shutdown()
        raise SystemExit(2)
    # One thread: the MultiThreadedExecutor cost ~30-50 % of a core at 50 Hz and let the 10 ms
    # timer and /esc_command wait up to ~110 ms on a loaded 2-core machine (longer than the
    # firmware's 100 ms watchdog); the serial port keeps its own thread.
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    _realtime_priority(node)
    gc.freeze()             # start-up objects out of the collector's scans (spinning.py)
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
