"""
controller: the /attitude_controller node, the control law (law.AttitudeLaw) on the graph.

Subscribes /attitude (sensor_msgs/Imu) and /attitude_setpoint (geometry_msgs/Vector3Stamped,
applied at its stamp, zero stamp = now; refused when not finite, roll/pitch clamped to
setpoint_max_tilt_rad, a bounded queue: setpoints.py); publishes /esc_command
(sensor_msgs/JointState, effort = pulse widths [us], stamped with the /attitude stamp it
answers), /controller/state
(JointState name/position = law signals) and /diagnostics. One law step per attitude sample, so
it runs in lockstep simulated time as in real time. Parameters come from params.py; `variant`
switches bumplessly in flight and loads the new variant's gains from the first
`<variant>.yaml` on `gains_search_path` (gain_sources.py; default config/tuned, then the
config/controller presets), within the same parameter request, so a per-gain value given in that
request or set afterwards wins; a variant with no gains file is refused. At start the gains of
the starting variant are loaded the same way, under the values given on the command line.
A watchdog thread publishes the stop command watchdog.STOP_LEAD_S (15 ms) before watchdog_s
(0.1 s) has passed since the last attitude was taken (its arrival less its transport delay,
from its header stamp: watchdog.transport_delay), and every watchdog_s while none comes, so
the stop leaves within watchdog_s of the last sample (watchdog.py); any non-finite input gives
the stop command too. A DDS write of an answer or the stop that blocks longer than
watchdog.WRITE_STALL_S (e.g. Fast DDS shared memory, not the project's transport: a reader's
port left locked by a killed process, up to 1 s, during which nothing leaves the node) is
logged with its system-clock start and counted in /diagnostics (write_stalls,
write_stall_max_ms). The mixer's supply voltage is
the stand's measured battery (/battery, from serial_bridge with the battery sense on) while a
fresh, plausible reading exists, else battery_v (supply.py; `battery_source: fixed` ignores the
topic); /diagnostics says which (supply_v, supply_source) and warns when a measurement went
stale or is implausible. While the stand reports itself disarmed (/esc_applied from
serial_bridge, its `armed` flag 0) the law's memories are held at reset, so an arming starts
from a clean law, as PX4 resets its rate integrators while disarmed: a controller that ran
on a resting, tilted stand had integrated the error for as long as the stand stood, and the
arming kicked the stand (FIL: -12 deg after 0.5 s of a decaying estimate, roll Ki 1.2). No
/esc_applied (plant_sim) = armed; /diagnostics says which (stand_armed).

Per sample the node reads /attitude as CDR bytes and publishes both answers from pre-serialized
templates (wire.py): rclpy's message conversions were most of a lockstep step.
"""
import math
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, qos_profile_sensor_data, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import BatteryState, Imu, JointState
from std_srvs.srv import Trigger

from . import gain_sources as gs
from . import interface as itf
from . import params as prm
from . import setpoints as spt
from . import supply
from . import wire
from .law import AttitudeLaw
from .param_names import NamedParameterErrors
from .spinning import spin_until_shutdown
from .variants import SIGNAL_NAMES
from .watchdog import STOP_LEAD_S, transport_delay, Watchdog, WRITE_STALL_S, WriteStalls

# At most one warning about refused, clamped or dropped setpoints per this long [s].
SETPOINT_WARN_S = 5.0

# /controller/state: the law's signals, then the ESC command of the same sample [us].
STATE_NAMES = list(SIGNAL_NAMES) + list(itf.ESC_NAMES)

_TYPES = {'double': Parameter.Type.DOUBLE, 'string': Parameter.Type.STRING,
          'double_array': Parameter.Type.DOUBLE_ARRAY, 'int': Parameter.Type.INTEGER}


def descriptor(spec):
    """Return the ParameterDescriptor of a params.py entry (description, unit, range)."""
    d = ParameterDescriptor(name=spec.name, type=_TYPES[spec.kind].value,
                            description=spec.text())
    if spec.kind == 'double':
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi))]
    elif spec.kind == 'int':
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    return d


def typed(name, value):
    """Return a parameter file value as the type `name` is declared with (1 -> 1.0 ...)."""
    kind = (prm.SPECS.get(name) or gs.SPECS.get(name) or spt.SPECS[name]).kind
    if kind == 'double':
        return float(value)
    if kind == 'double_array':
        return [float(v) for v in value]
    if kind == 'int':
        return int(value)
    return str(value)


def _set_stamp(m, v):
    m.header.stamp.sec, m.header.stamp.nanosec = v


def _answer_templates():
    """Return the CDR templates of /esc_command (stamp, effort) and /controller/state."""
    esc = JointState(name=list(itf.ESC_NAMES))
    esc.header.frame_id = itf.FRAME_ID
    n = len(STATE_NAMES)
    state = JointState(name=STATE_NAMES)
    state.header.frame_id = itf.FRAME_ID
    stamp = ('iI', (123456789, 987654321), _set_stamp)
    return (
        wire.SerializedTemplate(esc, {
            'stamp': stamp,
            'effort': ('4d', (1.25e-3, 2.5e-3, 3.75e-3, 5.0e-3),
                       lambda m, v: setattr(m, 'effort', list(v)))}, serialize_message),
        wire.SerializedTemplate(state, {
            'stamp': stamp,
            'position': (f'{n}d', tuple(1e-3 * (i + 1.125) for i in range(n)),
                         lambda m, v: setattr(m, 'position', list(v)))}, serialize_message))


class AttitudeController(NamedParameterErrors, Node):
    """Runs one of the five variants per axis on /attitude, answering with /esc_command."""

    def __init__(self):
        """Declare parameters, create the law, topics, the reset service and the watchdog."""
        super().__init__('attitude_controller')
        for spec in [*prm.SPECS.values(), *gs.SPECS.values(), *supply.SPECS.values(),
                     *spt.SPECS.values()]:
            self.declare_parameter(spec.name, spec.default, descriptor(spec))
        self._switch = None
        self._load_start_gains()
        values = {name: self._value(name) for name in prm.SPECS}
        reason = prm.check_all(values)
        if reason:
            raise SystemExit(f'attitude_controller: bad parameter file: {reason}')
        self.law = AttitudeLaw(values['variant'], values)
        self._compile_law()
        for name, check in [*((n, supply.check) for n in supply.SPECS),
                            *((n, spt.check) for n in spt.SPECS)]:
            reason = check(name, self.get_parameter(name).value)
            if reason:
                raise SystemExit(f'attitude_controller: bad parameter file: {reason}')
        self.supply = supply.SupplyVoltage()
        self._supply_kind = None
        self._configure_supply(values['battery_v'])
        self._watchdog_s = values['watchdog_s']
        self.add_pre_set_parameters_callback(self._add_variant_gains)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self.setpoints = spt.SetpointSchedule(*(self.get_parameter(n).value for n in spt.SPECS))
        self._setpoint_warned = None
        reliable = ReliabilityPolicy.RELIABLE
        self.esc_pub = self.create_publisher(
            JointState, itf.ESC_TOPIC, QoSProfile(depth=itf.ESC_QOS_DEPTH, reliability=reliable))
        self.state_pub = self.create_publisher(
            JointState, itf.STATE_TOPIC,
            QoSProfile(depth=itf.STATE_QOS_DEPTH, reliability=reliable))
        self.diag_pub = self.create_publisher(
            DiagnosticArray, itf.DIAGNOSTICS_TOPIC, QoSProfile(depth=10, reliability=reliable))
        sensor_qos = QoSProfile(depth=itf.ATTITUDE_QOS_DEPTH,
                                reliability=qos_profile_sensor_data.reliability,
                                durability=qos_profile_sensor_data.durability)
        self.create_subscription(Imu, itf.ATTITUDE_TOPIC, self._on_attitude, sensor_qos,
                                 raw=True)
        self._esc_wire, self._state_wire = _answer_templates()
        self.create_subscription(
            Vector3Stamped, itf.SETPOINT_TOPIC, self._on_setpoint,
            QoSProfile(depth=itf.SETPOINT_QOS_DEPTH, reliability=reliable), raw=True)
        self.create_subscription(BatteryState, itf.BATTERY_TOPIC, self._on_battery,
                                 QoSProfile(depth=10, reliability=reliable))
        self._stand_armed = None        # None: no /esc_applied seen (plant_sim): taken as armed
        self.create_subscription(JointState, itf.ESC_APPLIED_TOPIC, self._on_applied,
                                 QoSProfile(depth=10, reliability=reliable))
        self.create_service(Trigger, '~/reset', self._on_reset)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # /diagnostics once a second right after an answer went out (not from a timer that
        # could hold up an /attitude callback), or from this timer when no sample arrives.
        self.create_timer(1.0, self._diagnostics_if_due, clock=steady)
        self.create_timer(0.5, self._apply_supply, clock=steady)     # a reading going stale
        self._last_diag = time.monotonic()
        self._last_rx = None
        self._stale = False
        # One answer or one stop at a time: the watchdog's thread publishes the stop.
        self._lock = threading.Lock()
        self._diag_lock = threading.Lock()
        self._watchdog = Watchdog(self._watchdog_s, self._on_attitude_lost)
        self._writes = WriteStalls()        # made under self._lock
        self._stalls_seen = 0
        # Under simulated time the simulator owns time: a slow lockstep step is plant_sim's
        # stall to report, not a dead stand, and the law must not be reset mid-episode.
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        if self._sim_time:
            self.get_logger().info('use_sim_time: the attitude watchdog is off (the simulator '
                                   'reports stalls)')
        else:
            self._watchdog.start()
        self._sp_seen = (0, 0, 0)
        self._nonfinite = False
        self._periods = []
        self._computes = []
        self._last_stamp = None
        self._last_esc = None
        self._count = 0
        gains = self.get_parameter('gains_file').value
        source = f'gains from {gains}' if gains else 'the values given at start (no gains file)'
        self.get_logger().info(f'variant {self.law.variant} at {values["rate_hz"]:g} Hz, '
                               f'{source}')

    def _compile_law(self):
        """
        Step the law once on zeros and clear it: numba compiles (or loads) its kernel now.

        Before ~/reset and the subscriptions exist, so a client that waits for them (the demo,
        GraphSession) never meets a node that stops answering for the minutes a first, uncached
        compilation takes on two busy cores (it made a fresh clone's `make demo` time out).
        """
        # Said before, so a client waiting for the services can tell what takes the time.
        self.get_logger().info(f'compiling the control law: numba law_step_t, variant '
                               f'{self.law.variant} (cached after the first run)')
        start = time.monotonic()
        self.law.step(np.zeros(3), np.zeros(3), np.zeros(3))
        self.law.reset()
        took = time.monotonic() - start
        self.get_logger().info(f'control law compiled in {took:.0f} s (numba caches it)')

    def _load_start_gains(self):
        """Load the starting variant's gains file under the values given at start."""
        variant = self.get_parameter('variant').value
        search = self.get_parameter('gains_search_path').value
        if not search or variant not in prm.VARIANTS:
            return
        try:
            path, gains = gs.load(variant, search)
        except gs.GainsError as exc:
            self.get_logger().warn(f'{exc} Flying the values given at start.')
            return
        given = set(self._parameter_overrides)
        loaded = [Parameter(n, value=typed(n, v)) for n, v in gains.items() if n not in given]
        if not loaded:      # every value of the file was given at start: none came from it
            return
        self.set_parameters(loaded + [Parameter('gains_file', value=gs.display(path))])
        kept = len(given & set(gains))
        if kept:
            self.get_logger().info(f'{kept} values given at start win over {gs.display(path)}')

    def _add_variant_gains(self, parameters):
        """Pre-set: a `variant` change brings the new variant's gains into the same request."""
        self._switch = None
        variant = next((p.value for p in parameters if p.name == 'variant'), None)
        if variant is None or variant == self.law.variant or variant not in prm.VARIANTS:
            return parameters
        search = next((p.value for p in parameters if p.name == 'gains_search_path'),
                      self.get_parameter('gains_search_path').value)
        kept = [p for p in parameters if p.name != 'gains_file']
        if not search:
            self._switch = (variant, '', None)
            return kept + [Parameter('gains_file', value='')]
        try:
            path, gains = gs.load(variant, search)
        except gs.GainsError as exc:
            self._switch = (variant, None, str(exc))
            return parameters
        names = {p.name for p in parameters}
        self._switch = (variant, gs.display(path), None)
        loaded = [Parameter(n, value=typed(n, v)) for n, v in gains.items() if n not in names]
        return kept + loaded + [Parameter('gains_file', value=self._switch[1])]

    def _value(self, name):
        value = self.get_parameter(name).value
        return list(value) if prm.SPECS[name].kind == 'double_array' else value

    def _validate(self, parameters):
        values = {name: self._value(name) for name in prm.SPECS}
        switch = self._switch
        if switch and switch[2]:
            return SetParametersResult(successful=False, reason=switch[2])
        for p in parameters:
            if p.name == 'gains_file' and switch is None:
                return SetParametersResult(
                    successful=False, reason='gains_file is set by the node when variant '
                    'changes; set gains_search_path to choose where gains come from.')
            if p.name in gs.SPECS:
                continue
            if p.name in supply.SPECS or p.name in spt.SPECS:
                check = supply.check if p.name in supply.SPECS else spt.check
                reason = check(p.name, p.value)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
                continue
            value = list(p.value) if isinstance(p.value, (list, tuple)) or hasattr(
                p.value, 'tolist') else p.value
            reason = prm.check(p.name, value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            values[p.name] = value
        reason = prm.check_all(values)
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def _apply(self, parameters):
        names = {p.name for p in parameters}
        values = {name: self._value(name) for name in prm.SPECS}
        if names & set(spt.SPECS):
            self.setpoints.configure(*(self.get_parameter(n).value for n in spt.SPECS))
        if names - {'variant'} - set(gs.SPECS) - set(supply.SPECS) - set(spt.SPECS):
            with self._lock:
                self.law.configure(values)      # back to battery_v: the supply is set again
            self._watchdog_s = values['watchdog_s']
            self._watchdog.configure(self._watchdog_s)
        self._configure_supply(values['battery_v'])
        if values['variant'] != self.law.variant:
            old = self.law.variant
            self.law.set_variant(values['variant'])
            switch, self._switch = self._switch, None
            source = (f'gains from {switch[1]}' if switch and switch[1] else
                      'gains kept (gains_search_path is empty)')
            self.get_logger().info(f'variant switched {old} -> {values["variant"]} (bumpless), '
                                   f'{source}')

    def _configure_supply(self, battery_v):
        self.supply.configure(self.get_parameter('battery_source').value, battery_v,
                              self.get_parameter('battery_timeout_s').value,
                              self.get_parameter('battery_filter_s').value)
        self._apply_supply()

    def _on_battery(self, msg):
        self.supply.reading(float(msg.voltage), time.monotonic())
        self._apply_supply()

    def _apply_supply(self):
        """Give the mixer the supply voltage in effect now; log when its source changes."""
        volts, why, warn = self.supply.state(time.monotonic())
        if volts != self.law.supply_voltage():
            self.law.set_supply_voltage(volts)
        kind = 'measured' if why == 'measured' else 'battery_v'
        if kind != self._supply_kind:
            if self._supply_kind is not None or kind == 'measured':
                text = f'mixer supply voltage {volts:.2f} V: {why}'
                if warn:        # (an rclpy call site keeps one severity)
                    self.get_logger().warn(text)
                else:
                    self.get_logger().info(text)
            self._supply_kind = kind
        self._supply_why = (volts, why, warn)

    def _on_applied(self, msg):
        """Keep the stand's arming state from the board's applied pulses (its `armed` flag)."""
        names = list(msg.name)
        at = names.index('armed') if 'armed' in names else len(msg.effort)
        if at >= len(msg.effort):
            return
        armed = bool(msg.effort[at] > 0.5)
        with self._lock:
            was, self._stand_armed = self._stand_armed, armed
        if was is not None and was != armed:
            self.get_logger().info('stand armed: the law starts from clean memories' if armed
                                   else 'stand disarmed: the law\'s memories held at reset')

    def _on_setpoint(self, data):
        setpoint = wire.read_vector3_stamped(data)
        if setpoint is None:                # not little-endian CDR: let rclpy decode it
            m = deserialize_message(data, Vector3Stamped)
            setpoint = ((m.header.stamp.sec, m.header.stamp.nanosec),
                        (m.vector.x, m.vector.y, m.vector.z))
        (sec, nanosec), value = setpoint
        what = self.setpoints.add(sec * 1_000_000_000 + nanosec, value)
        if what != 'ok':
            self._warn_setpoint(what, value)

    def _warn_setpoint(self, what, value):
        """Say why a setpoint was not taken as sent, at most once per SETPOINT_WARN_S."""
        now = time.monotonic()
        if self._setpoint_warned is not None and now - self._setpoint_warned < SETPOINT_WARN_S:
            return
        self._setpoint_warned = now
        s = self.setpoints
        why = {'clamped': f'roll/pitch clamped to +-{math.degrees(s.max_tilt_rad):.1f} deg '
                          '(setpoint_max_tilt_rad)',
               'dropped': f'dropped: {s.queue_max} future setpoints are queued '
                          '(setpoint_queue_max; the latest-stamped go first)'}.get(
                              what, f'{what}: the last setpoint stays in effect')
        self.get_logger().warn(
            f'/attitude_setpoint ({", ".join(f"{c:.6g}" for c in value)}) rad {why}; so far '
            f'{s.refused} refused, {s.clamped} clamped, {s.dropped} dropped (at most one '
            f'warning per {SETPOINT_WARN_S:g} s; counts in /diagnostics)')

    def _on_attitude(self, data):
        with self._lock:
            self._step(data)
        if self._writes.pending():
            self._report_stalls()
        if self._last_rx - self._last_diag >= 1.0:
            self._diagnostics()

    def _step(self, data):
        """Answer one /attitude sample (CDR bytes): step the law, publish the answers."""
        t0 = time.perf_counter()
        sample = wire.read_imu(data)
        if sample is None:                  # not little-endian CDR: let rclpy decode it
            m = deserialize_message(data, Imu)
            o, a = m.orientation, m.angular_velocity
            sample = ((m.header.stamp.sec, m.header.stamp.nanosec), (o.x, o.y, o.z, o.w),
                      (a.x, a.y, a.z))
        stamp, q, w = sample
        if self._stale:
            self.law.reset()
            self.get_logger().info('attitude back after the watchdog stop; memories cleared')
        self._stale = False
        self._last_rx = time.monotonic()
        stamp_ns = stamp[0] * 1_000_000_000 + stamp[1]
        # The watchdog counts from the sample's stamp (its delay on the way is in the 100 ms).
        self._watchdog.feed(transport_delay((time.time_ns() - stamp_ns) * 1e-9))
        y = itf.quaternion_to_euler(*q) if all(
            math.isfinite(c) for c in q) else (math.nan,) * 3
        if stamp_ns == self._last_stamp and self._last_esc is not None:
            # A re-sent sample (lockstep retry over best effort): answer it again, do not step
            # the law twice on one sample.
            self._publish_esc(stamp, self._last_esc)
            return
        r = self.setpoints.at(stamp_ns)
        if self._stand_armed is False:
            self.law.reset()            # nothing integrates on a stand that is not flying
        esc = self.law.step(r, y, w)[0]
        self._last_esc = esc = tuple(esc.tolist())
        sig = self.law.signal_row()
        self._nonfinite = bool(sig[-1] > 0.5)
        self._publish_esc(stamp, esc)
        if self.state_pub.get_subscription_count():     # no reader: skip its ~6 us per step
            self._writes.write(self.state_pub.publish, self._state_wire.fill(
                stamp=stamp, position=(*sig.tolist(), *esc)), self.state_pub.topic_name)
        if self._last_stamp is not None:
            self._periods.append((stamp_ns - self._last_stamp) * 1e-9)
        self._last_stamp = stamp_ns
        self._count += 1
        self._computes.append(time.perf_counter() - t0)

    def _publish_esc(self, stamp, esc):
        """Publish /esc_command: `esc` [us] (4 floats) answering the sample (sec, nanosec)."""
        self._writes.write(self.esc_pub.publish, self._esc_wire.fill(stamp=stamp, effort=esc),
                           self.esc_pub.topic_name)

    def _report_stalls(self):
        """Log the DDS writes that blocked (noted by self._writes) since the last report."""
        with self._lock:
            stalls = self._writes.take()
        for what, took, start in stalls:
            self.get_logger().warn(
                f'DDS write of {what} blocked {took * 1e3:.0f} ms (from {start:.3f} s, system '
                f'clock): no answer and no stop left the node meanwhile (with Fast DDS shared '
                f'memory, e.g. the LOCALHOST discovery range: a reader\'s port that a killed '
                f'process left locked; docs/ros_interface.md, Transport)')

    def _on_attitude_lost(self, since_s):
        """Watchdog thread: no /attitude for since_s [s]: publish the stop command."""
        with self._lock:
            if not self._watchdog.expired():        # a sample came in meanwhile
                return
            first, self._stale = not self._stale, True
            # Stamp zero: the stop answers no sample (a lockstep plant never takes it for one).
            self._publish_esc((0, 0), tuple(float(e) for e in self.law.stop_command()))
        if self._writes.pending():
            self._report_stalls()
        if first:
            self.get_logger().warn(f'no /attitude for {since_s * 1e3:.0f} ms: stop command '
                                   f'(watchdog_s {self._watchdog_s:g} s, sent '
                                   f'{STOP_LEAD_S * 1e3:g} ms early)')
            self._diagnostics()

    def destroy_node(self):
        """Stop the watchdog's thread, then destroy the node."""
        self._watchdog.close()
        super().destroy_node()

    def _on_reset(self, request, response):
        with self._lock:
            self.law.reset()
            self._last_stamp = self._last_esc = None
        response.success = True
        response.message = 'controller memories cleared'
        return response

    def _diagnostics_if_due(self):
        if time.monotonic() - self._last_diag >= 1.5:
            self._diagnostics()

    def _diagnostics(self):
        with self._diag_lock:       # from the executor or the watchdog's thread
            self._publish_diagnostics()

    def _publish_diagnostics(self):
        self._last_diag = time.monotonic()
        status = DiagnosticStatus(name='attitude_controller', hardware_id='controller')
        periods = np.array(self._periods[-200:]) if self._periods else np.zeros(1)
        computes = np.array(self._computes[-200:]) if self._computes else np.zeros(1)
        failsafe = self._stale or self._nonfinite
        volts, why, warn = self._supply_why
        sp = self.setpoints
        counts = (sp.refused, sp.clamped, sp.dropped)
        notes = [f'supply {why}'] if warn else []
        if counts != self._sp_seen:     # since the last /diagnostics
            notes.append('setpoints ' + ', '.join(
                f'{n - o} {k}' for k, n, o in zip(('refused', 'clamped', 'dropped'), counts,
                                                  self._sp_seen) if n != o))
        self._sp_seen = counts
        stalls = self._writes.count
        if stalls != self._stalls_seen:
            notes.append(f'{stalls - self._stalls_seen} DDS writes blocked over '
                         f'{WRITE_STALL_S * 1e3:.0f} ms')
            self._stalls_seen = stalls
        status.level = (DiagnosticStatus.ERROR if failsafe else
                        DiagnosticStatus.WARN if notes else DiagnosticStatus.OK)
        status.message = ('stop command: ' + ('no attitude' if self._stale else 'non-finite')
                          if failsafe else '; '.join(['running', *notes]))
        status.values = [KeyValue(key=k, value=v) for k, v in (
            ('variant', self.law.variant),
            ('gains_file', self.get_parameter('gains_file').value),
            ('failsafe', str(failsafe).lower()),
            ('supply_v', f'{self.law.supply_voltage():.3f}'),
            ('supply_source', why),
            ('stand_armed', {None: 'unknown (no /esc_applied): taken as armed', True: 'true',
                             False: 'false: memories held at reset'}[self._stand_armed]),
            ('samples', str(self._count)),
            ('watchdog_stops', str(self._watchdog.expiries)),
            ('write_stalls', str(stalls)),
            ('write_stall_max_ms', f'{self._writes.max_s * 1e3:.1f}'),
            ('setpoints_queued', str(len(sp))),
            ('setpoints_refused', str(sp.refused)),
            ('setpoints_clamped', str(sp.clamped)),
            ('setpoints_dropped', str(sp.dropped)),
            ('loop_period_mean_s', f'{periods.mean():.6f}'),
            ('loop_period_max_s', f'{periods.max():.6f}'),
            ('compute_median_us', f'{np.median(computes) * 1e6:.1f}'),
            ('compute_max_us', f'{computes.max() * 1e6:.1f}'))]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)
        self._periods = self._periods[-200:]
        self._computes = self._computes[-200:]


def main(args=None):
    """Run the node until shut down."""
    rclpy.init(args=args)
    try:
        node = AttitudeController()
    except InvalidParameterValueException as exc:     # a bad -p or parameter file value
        print(f'attitude_controller: {exc}', flush=True)
        rclpy.try_shutdown()
        raise SystemExit(2)
    spin_until_shutdown(node)


if __name__ == '__main__':
    main()
