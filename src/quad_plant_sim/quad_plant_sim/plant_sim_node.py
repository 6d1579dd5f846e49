"""
The plant_sim node: the simulated stand on /attitude and /esc_command, real time or lockstep.

When a command takes effect (interface.py): the plant applies an /esc_command as soon as it
arrives. realtime: a tick at every 50 Hz deadline of the monotonic clock (fired by the spin loop
with a polled tail, realtime_tick: deadline; or a ROS wall timer, realtime_tick: timer)
integrates the wall time elapsed since the last tick (a late tick does not let the plant fall
behind the stamps), switching to each command at its arrival time (sub-step resolution, 1 ms),
then publishes the sample stamped with the wall time; so a command acts at t_k + measured
latency. /diagnostics follow every 50th sample. On a shared machine run it (and the controller)
with QUAD_RT_PRIORITY=10 (sim_graph --rt-priority 10, see quad_attitude_control.spinning):
SCHED_FIFO keeps the tick jitter and the link latency at their unloaded values. lockstep: the
node publishes the attitude of step k (stamp t_k = k / rate_hz) and integrates [t_k, t_k+1) only
when the command stamped t_k arrives, so it acts at t_k exactly (zero latency, as the batch
evaluator); /clock carries t_k on the first sample after start, reset and unpause and then every
lockstep_clock_every steps (monotonic; nodes take the sample time from the stamps, not from
/clock).

Lockstep episode semantics (what GraphSession.run_episode relies on):
- Every new sample has a strictly larger stamp than the one before. The only repetition is a
  resend of the sample still waiting for its answer (every lockstep_retry_s without one, and
  at unpause if it went out before the pause): same stamp, same values.
- ~/pause true: the step in flight completes (the answer to the sample already out is still
  applied), then nothing is published and no stall is counted until ~/pause false.
- ~/reset: the stand goes back to its initial state and k advances by one, so answers to older
  samples are stale (ignored, counted). While paused it publishes nothing: the unpause publishes
  the first sample of the episode (t0 = its stamp, with /clock). While running it publishes
  that sample at once. The response says the stamp of that first sample ("; next sample
  stamp <ns> ns"), so a client can queue the episode's whole setpoint schedule beforehand.
- lockstep_pause_at_ns = t_end > 0: the step whose next sample is the first stamped >= t_end
  pauses the node (as ~/pause true), once, so an episode ends exactly there however slowly
  its client reads; ~/pause false goes on from that sample (and does not pause again).
- A command whose stamp is not that of the sample waiting for its answer is ignored (counted
  as stale_commands in /diagnostics).
/esc_command is taken by joint name esc1..esc4 exactly as serial_bridge takes it
(quad_attitude_control.command_check): unknown, duplicate or missing names, or a value that is
not finite or outside 800-2200 us, is a fault: the simulated motors take the stop pulse
(esc.min_us) for that and every later command until ~/reset (latched, as the bridge disarms),
the fault is logged and /diagnostics goes ERROR at once (esc_command_fault, counted in
esc_command_faults). In lockstep a faulty answer to the waiting sample still steps the stand.
Without an answer it republishes the sample every lockstep_retry_s and reports a stall on
/diagnostics (WARN) after lockstep_timeout_s; it never blocks. Another publisher on its /clock
(a second lockstep graph in the same namespace, a bag played with --clock) is a WARN on
/diagnostics and one logged warning: sim-time nodes would mix the two times.
"""
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from quad_attitude_control import command_check, interface, wire
from quad_attitude_control.param_names import NamedParameterErrors
from quad_attitude_control.spinning import Periodic, spin_until_shutdown
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool, Trigger

from .params import ALL_PARAMS, BY_NAME, check
from .stand import Stand

# The pre-serialized /attitude and /clock (wire.py): publishing bytes skips rclpy's
# Python-to-C conversion (about 2/3 of the cost of publishing an Imu here).


class SerializedTemplate(wire.SerializedTemplate):
    """A wire.SerializedTemplate serialized by rclpy (fields overwritten in place)."""

    def __init__(self, msg, setters):
        """Serialize `msg` after `setters` {name: (fmt, values, setter)} wrote the markers."""
        super().__init__(msg, setters, serialize_message)


# The largest stamp a builtin_interfaces/Time carries (int32 seconds) [ns].
MAX_STAMP_NS = (2 ** 31 - 1) * 10 ** 9 + 999_999_999

# name: (default, description, range (low, high) or the allowed strings).
NODE_PARAMS = {
    'mode': ('realtime', 'realtime (wall clock) or lockstep (publishes /clock).',
             ('realtime', 'lockstep')),
    'lockstep_retry_s': (0.05, 'Republish /attitude after this long without a command [s].',
                         (0.001, 10.0)),
    'lockstep_timeout_s': (1.0, 'Report a stall on /diagnostics after this long [s].',
                           (0.01, 3600.0)),
    'lockstep_clock_every': (10, 'Publish /clock every this many lockstep steps (>= 1).',
                             (1, 1_000_000)),
    'lockstep_pause_at_ns': (0, 'Lockstep: pause by itself instead of publishing a sample '
                             'stamped at or after this sim time [ns]; 0 = never.',
                             (0, MAX_STAMP_NS)),
    'realtime_tick': ('deadline', 'realtime: deadline (absolute monotonic deadlines, polled '
                      'tail) or timer (a ROS wall timer).', ('deadline', 'timer')),
}


def _node_descriptor(default, desc, allowed):
    if isinstance(default, str):
        return ParameterDescriptor(description=f"{desc} One of: {', '.join(allowed)}.")
    low, high = allowed
    d = ParameterDescriptor(description=f'{desc} Range {low:g} .. {high:g}.')
    if isinstance(default, int):
        d.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
    else:
        d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
    return d


def _set_stamp(m, v):
    m.header.stamp.sec, m.header.stamp.nanosec = v


def _set_clock(m, v):
    m.clock.sec, m.clock.nanosec = v


def _set_orientation(m, v):
    o = m.orientation
    o.x, o.y, o.z, o.w = v


def _set_rates(m, v):
    a = m.angular_velocity
    a.x, a.y, a.z = v


def _descriptor(p):
    d = ParameterDescriptor(description=f'{p.description} [{p.unit}]')
    if isinstance(p.default, bool):
        return d
    if isinstance(p.default, int):
        d.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high), step=1)]
    else:
        d.floating_point_range = [FloatingPointRange(from_value=float(p.low),
                                                     to_value=float(p.high))]
    return d


class PlantSim(NamedParameterErrors, Node):
    """The stand model as a node: /attitude out, /esc_command in, ~/reset, ~/pause."""

    def __init__(self):
        """Declare parameters, build the stand, create topics, services and timers."""
        super().__init__('plant_sim')
        for p in ALL_PARAMS:
            self.declare_parameter(p.name, p.default, _descriptor(p))
        for name, (default, desc, allowed) in NODE_PARAMS.items():
            self.declare_parameter(name, default, _node_descriptor(default, desc, allowed))
        self.mode = self.get_parameter('mode').value
        if self.mode not in ('realtime', 'lockstep'):
            raise ValueError(f"mode must be 'realtime' or 'lockstep', got {self.mode!r}.")
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._applied)
        self._build_stand()
        self._compile_stand()

        # Lockstep offers reliable delivery with a deep history (compatible with sensor-data
        # readers such as the controller), so a recorder that lags the graph loses no sample;
        # real time publishes sensor data exactly as serial_bridge does.
        att_qos = qos_profile_sensor_data if self.mode == 'realtime' else QoSProfile(
            depth=interface.STATE_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_att = self.create_publisher(Imu, interface.ATTITUDE_TOPIC, att_qos)
        reliable1 = QoSProfile(depth=interface.ESC_QOS_DEPTH,
                               reliability=ReliabilityPolicy.RELIABLE)
        self.pub_clock = self.create_publisher(Clock, interface.CLOCK_TOPIC, reliable1)
        self.pub_diag = self.create_publisher(DiagnosticArray, interface.DIAGNOSTICS_TOPIC, 10)
        self.create_subscription(JointState, interface.ESC_TOPIC, self._on_command, reliable1,
                                 raw=True)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)

        self.paused = False
        self.k = 1                               # lockstep step index: t_k = k / rate_hz
        self.cmd = np.full(4, self.esc_min)      # the command the ESCs hold
        self.pending = []                        # realtime: (substep offset, esc[4])
        self.latencies_ns = []
        self.periods_ns = []
        self.stalls = 0
        self.stale = 0
        self.steps = 0
        self.esc_faults = 0                      # /esc_command messages that are no command
        self.esc_fault = None                    # why the first of them (latched until ~/reset)
        self._names, self._order, self._names_problem = None, None, None
        imu = Imu()
        imu.header.frame_id = interface.FRAME_ID
        imu.linear_acceleration_covariance[0] = -1.0
        self._imu_wire = SerializedTemplate(imu, {
            'stamp': ('iI', (123456789, 987654321), _set_stamp),
            'orientation': ('4d', (1.25e-3, 2.5e-3, 3.75e-3, 5.0e-3), _set_orientation),
            'rates': ('3d', (6.25e-3, 7.5e-3, 8.75e-3), _set_rates)})
        self._clock_wire = SerializedTemplate(Clock(), {
            'clock': ('iI', (123456789, 987654321), _set_clock)})
        self.periodic = None                     # realtime ticks, fired by the spin loop
        self._clock_warned = False
        self._ticks = 0
        if self.mode == 'realtime':
            self._last_tick = None
            tick = self.get_parameter('realtime_tick').value
            if tick == 'deadline':
                self.periodic = Periodic(1.0 / self.stand.rate_hz, self._on_tick)
            elif tick == 'timer':
                self.create_timer(1.0 / self.stand.rate_hz, self._on_tick)
            else:
                raise ValueError(f"realtime_tick must be 'deadline' or 'timer', got {tick!r}.")
        else:
            self._waiting_since = time.monotonic()
            self._last_send = self._waiting_since
            self._stalled = False
            self._outstanding = False        # the sample of step k is out, unanswered
            self._pause_at_ns = int(self.get_parameter('lockstep_pause_at_ns').value)
            self._clock_every = int(self.get_parameter('lockstep_clock_every').value)
            if self._clock_every < 1:
                raise ValueError('lockstep_clock_every must be >= 1, got '
                                 f'{self._clock_every}.')
            self._next_clock_k = 0           # publish /clock when k reaches this
            self.create_timer(min(self.get_parameter('lockstep_retry_s').value, 0.05),
                              self._on_watchdog)
            self._publish_sample(self._sim_stamp_ns())
            self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(f'plant_sim running in {self.mode} mode at '
                               f'{self.stand.rate_hz:g} Hz (RK4 h = {self.stand.h * 1e3:g} ms)')

    def _compile_stand(self):
        """
        Run the mode's kernels once and reset the stand: numba compiles (or loads) them now.

        Before the services and the command subscription exist: a first, uncached compilation
        takes minutes on two busy cores, and inside the first command's callback it kept
        ~/pause and ~/reset from answering (a fresh clone's `make demo` timed out on it).
        """
        # Said before, so a client waiting for the services can tell what takes the time.
        self.get_logger().info(f'compiling the stand model: numba plant_advance, {self.mode} '
                               'mode (cached after the first run)')
        start = time.monotonic()
        esc = np.full(4, self.esc_min)
        if self.mode == 'lockstep':
            self.stand.step(esc)
        else:
            self.stand.advance(esc, n_substeps=1)
            self.stand.measure()
        self.stand.reset()
        took = time.monotonic() - start
        self.get_logger().info(f'stand model compiled in {took:.0f} s (numba caches it)')

    # --- parameters -------------------------------------------------------------------------
    def _build_stand(self):
        values = {p.name: self.get_parameter(p.name).value for p in ALL_PARAMS}
        self.stand = Stand(values)
        self._sample = None                 # lockstep: measured after a step, not yet published
        self.esc_min = values['esc.min_us']
        self.dt_ns = int(round(1e9 / self.stand.rate_hz))

    def _validate(self, params):
        for p in params:
            if p.name in ('mode', 'realtime_tick') and p.value != self.get_parameter(
                    p.name).value:
                return SetParametersResult(successful=False,
                                           reason=f'{p.name} is fixed at start; restart.')
            if p.name in BY_NAME:
                reason = check(p.name, p.value)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
            if p.name in ('rate_hz', 'integration.substep_s') and self.mode == 'lockstep':
                return SetParametersResult(successful=False,
                                           reason=f'{p.name} is fixed at start; restart.')
        return SetParametersResult(successful=True)

    def _applied(self, params):
        for p in params:
            if p.name == 'lockstep_pause_at_ns':
                self._pause_at_ns = int(p.value)
        if any(p.name in BY_NAME for p in params):
            self._build_stand()
            self.get_logger().info('plant parameters changed: stand rebuilt and reset')

    # --- services ---------------------------------------------------------------------------
    def _on_reset(self, request, response):
        self.stand.reset()
        self._sample = None
        self.cmd[:] = self.esc_min
        self.pending.clear()
        self.esc_fault = None               # a latched /esc_command fault ends here
        response.success, response.message = True, 'stand back at its initial state'
        if self.mode == 'lockstep':
            self.k += 1                     # a fresh stamp: answers to the old sample are stale
            # The episode's clock is known before it starts: a setpoint schedule can then be
            # queued in full while paused (quad_tuning.graph_session reads this).
            response.message += f'; next sample stamp {self._sim_stamp_ns()} ns'
            self._outstanding = False
            self._next_clock_k = 0          # the first sample after a reset carries /clock
            if not self.paused:             # paused: the unpause publishes the first sample
                self._publish_sample(self._sim_stamp_ns())
        return response

    def _on_pause(self, request, response):
        was_paused, self.paused = self.paused, bool(request.data)
        response.success = True
        response.message = 'paused' if self.paused else 'running'
        if was_paused and not self.paused and self.mode == 'lockstep':
            # The sample of step k goes out now; if it went out before the pause and is still
            # unanswered, this is a resend of the same stamp (as the retry), never a new one.
            self._publish_sample(self._sim_stamp_ns(), resend=self._outstanding)
        return response

    # --- commands ---------------------------------------------------------------------------
    def _on_command(self, data):
        command = wire.read_joint_state(data)
        if command is None:                 # not little-endian CDR: let rclpy decode it
            m = deserialize_message(data, JointState)
            command = ((m.header.stamp.sec, m.header.stamp.nanosec), tuple(m.name),
                       tuple(m.effort))
        (sec, nanosec), names, effort = command
        esc = np.array(self._by_name(names, effort), dtype=np.float64)
        stamp = sec * 1_000_000_000 + nanosec
        if self.mode == 'lockstep':
            if stamp != self._sim_stamp_ns() or not self._outstanding:
                self.stale += 1
                return
            # Advance and measure in one compiled call; the sample waits in _sample if the
            # episode pauses here (the unpause publishes it: one sensor draw per step either way).
            self._sample = self.stand.step(esc.reshape(1, 4))
            self.cmd[:] = esc
            self.k += 1
            self.steps += 1
            self._outstanding = False
            stamp = self._sim_stamp_ns()
            if stamp - self.dt_ns < self._pause_at_ns <= stamp:
                self.paused = True          # the episode's end (once): as ~/pause true
            if not self.paused:             # paused: step k completes, k + 1 waits for unpause
                self._publish_sample(self._sim_stamp_ns())
            return
        now = self.get_clock().now().nanoseconds
        if stamp > 0:
            self.latencies_ns.append(now - stamp)
        if self._last_tick is None:
            self.cmd[:] = esc
            return
        offset = (now - self._last_tick) / (self.stand.h * 1e9)
        self.pending.append((int(round(offset)), esc))

    def _by_name(self, names, effort):
        """Return the pulses of esc1..esc4 [us]; a fault (latched): the stop pulse."""
        if names != self._names:            # a stream keeps its names: checked once
            self._names = names
            self._order, self._names_problem = command_check.name_order(names)
        order = self._order
        if order is None or len(effort) != 4:
            problem = self._names_problem or (
                'needs 4 names esc1..esc4 and 4 efforts [us], got %d names and %d efforts'
                % (len(names), len(effort)))
        else:
            e1, e2, e3, e4 = effort = (effort[order[0]], effort[order[1]], effort[order[2]],
                                       effort[order[3]])
            lo, hi = command_check.PULSE_MIN_US, command_check.PULSE_MAX_US
            # (one chained comparison per value, False for NaN: the reason only on a fault)
            problem = None if (lo <= e1 <= hi and lo <= e2 <= hi and lo <= e3 <= hi
                               and lo <= e4 <= hi) else command_check.value_problem(
                                   effort, lo, hi)
        if problem:
            self._command_fault(problem)
        return (self.esc_min,) * 4 if self.esc_fault else effort

    def _command_fault(self, problem):
        self.esc_faults += 1
        if self.esc_fault:
            return
        self.esc_fault = problem
        self.get_logger().error(f'/esc_command fault: {problem}. The simulated motors are at '
                                'the stop pulse until ~/reset: fix the controller.')
        self._publish_diagnostics()

    # --- realtime ---------------------------------------------------------------------------
    def _on_tick(self):
        now = self.get_clock().now().nanoseconds
        if self._last_tick is not None:
            self.periods_ns.append(now - self._last_tick)
        if not self.paused and self._last_tick is not None:
            self._integrate_period(now - self._last_tick)
        self._last_tick = now
        self.pending = []
        self._publish_sample(now)
        # Diagnostics once a second, right after a sample went out: on a timer of their own
        # they would now and then hold up a tick by their ~1 ms.
        self._ticks += 1
        if self._ticks % int(round(self.stand.rate_hz)) == 0:
            self._publish_diagnostics()

    def _integrate_period(self, elapsed_ns):
        # Integrate the wall time that really elapsed (a late or skipped timer tick must not
        # let the plant fall behind the stamps), at most 1 s after a long stall.
        n = min(int(round(elapsed_ns / (self.stand.h * 1e9))), int(round(1.0 / self.stand.h)))
        done = 0
        for offset, esc in self.pending:
            offset = min(max(offset, done), n)
            self.stand.advance(self.cmd, n_substeps=offset - done)
            done = offset
            self.cmd[:] = esc
        self.stand.advance(self.cmd, n_substeps=n - done)
        self.steps += 1

    # --- lockstep ---------------------------------------------------------------------------
    def _sim_stamp_ns(self):
        return self.k * self.dt_ns

    def _on_watchdog(self):
        if self.paused or not self._outstanding:
            self._waiting_since = time.monotonic()
            return
        now = time.monotonic()
        if now - self._last_send >= self.get_parameter('lockstep_retry_s').value:
            self._publish_sample(self._sim_stamp_ns(), resend=True)
        if (not self._stalled and
                now - self._waiting_since >= self.get_parameter('lockstep_timeout_s').value):
            self._stalled = True
            self.stalls += 1
            self.get_logger().warn(f'lockstep stalled: no /esc_command for t = '
                                   f'{self._sim_stamp_ns() / 1e9:.3f} s')
            self._publish_diagnostics()

    # --- output -----------------------------------------------------------------------------
    def _publish_sample(self, stamp_ns, resend=False):
        if resend:
            self.pub_att.publish(self._imu_wire.last)
        else:
            att, rates = self.stand.measure() if self._sample is None else self._sample
            self._sample = None
            self.pub_att.publish(self._imu_wire.fill(
                stamp=divmod(stamp_ns, 10 ** 9),
                orientation=interface.euler_to_quaternion(*att[0].tolist()),
                rates=tuple(rates[0].tolist())))
        if self.mode != 'lockstep':
            return
        # /clock after the sample: a node reading t_k from its clock has the sample on its way.
        if resend or self.k >= self._next_clock_k:
            self._next_clock_k = self.k + self._clock_every
            self.pub_clock.publish(self._clock_wire.fill(clock=divmod(stamp_ns, 10 ** 9)))
        self._outstanding = True
        self._last_send = time.monotonic()
        if not resend:
            self._waiting_since = self._last_send
            if self._stalled:
                self._stalled = False
                self._publish_diagnostics()

    def _shared_clock(self):
        """Return why this lockstep plant's clock is not its own ('' if it is), logged once."""
        topic = self.pub_clock.topic_name
        if self.mode != 'lockstep' or self.count_publishers(topic) <= 1:
            return ''
        why = (f'another node publishes {topic}: sim-time nodes take whichever time came '
               'last; give each lockstep graph its own namespace (sim_graph --namespace, which '
               'remaps /clock into it)')
        if not self._clock_warned:
            self._clock_warned = True
            self.get_logger().warn(why)
        return why

    def _publish_diagnostics(self):
        status = DiagnosticStatus(name='plant_sim', hardware_id='simulated stand')
        stalled = self.mode == 'lockstep' and self._stalled
        shared = self._shared_clock()
        status.level = DiagnosticStatus.WARN if stalled or shared else DiagnosticStatus.OK
        # A stalled plant still says when its clock is shared (the stall message hid it: the
        # warning test failed whenever the first plant had stalled before the second started).
        status.message = '; '.join(m for m in (
            'stalled: waiting for /esc_command' if stalled else '', shared) if m) or (
            'paused' if self.paused else f'running ({self.mode})')
        if self.esc_fault:
            status.level = DiagnosticStatus.ERROR
            status.message += (f', /esc_command fault: {self.esc_fault} (motors at the stop '
                               'pulse until ~/reset)')
        window = int(round(5.0 * self.stand.rate_hz))         # the figures cover the last 5 s
        del self.latencies_ns[:-window], self.periods_ns[:-window]
        lat = np.array(self.latencies_ns) / 1e6
        per = np.array(self.periods_ns) / 1e6
        values = {'mode': self.mode, 'steps': self.steps, 'stalls': self.stalls,
                  'stale_commands': self.stale, 'sim_time_s': f'{self.stand.time:.3f}',
                  'esc_command_faults': self.esc_faults,
                  'esc_command_fault': self.esc_fault or 'none'}
        if self.periodic is not None:       # deadlines passed by more than a period
            values['missed_ticks'] = self.periodic.missed
        if lat.size:
            values['latency_p50_ms'] = f'{np.percentile(lat, 50):.3f}'
            values['latency_p99_ms'] = f'{np.percentile(lat, 99):.3f}'
        if per.size:
            values['period_jitter_p99_ms'] = (
                f'{np.percentile(np.abs(per - 1e3 / self.stand.rate_hz), 99):.3f}')
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)


def main(args=None):
    """Run the plant_sim node until Ctrl-C."""
    rclpy.init(args=args)
    try:
        node = PlantSim()
    except (ValueError, InvalidParameterValueException) as exc:
        print(f'plant_sim: {exc}')
        rclpy.try_shutdown()
        raise SystemExit(2)
    spin_until_shutdown(node, node.periodic)


if __name__ == '__main__':
    main()
