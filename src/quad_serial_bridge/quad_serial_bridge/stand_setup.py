"""
The bridge's "before propellers spin" services, topics and parameters (a SerialBridge mixin).

ESC throttle-range calibration, motor test, IMU calibration, the spin-up ramp and the battery
floor, all through standard interfaces (std_srvs Trigger / SetBool, parameters for the
arguments), plus the topics of what the board applied (`esc_applied`) and its battery
(`battery`). The rules live in the firmware (REQUEST / STATUS frames, docs/serial_protocol.md)
and in the pure modules link.py and motor_test.py; this module moves requests and answers.
Services that wait for the board are coroutines: the single-threaded executor keeps serving
/esc_command and /diagnostics while they wait (the link's timeouts, keepalives and the motor
test's pulses run in the bridge's tick thread, at LinkSupervisor.next_deadline).
Parameter changes apply at once: battery_min_v is the link's arming floor at the next check;
it, spinup_ramp_s and imu_orientation go to the board from the tick thread and again until the
board's STATUS shows them (LinkSupervisor.settings), and arming is refused while it does not;
the board refuses a new ramp or mounting while armed, so the bridge refuses those two changes
then (and the mounting during a calibration), with the reason. Requests have their own ids and
are resent until answered (link.py); an ESC calibration start that gets no answer is aborted.
"""
from dataclasses import replace
import time

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.task import Future
from sensor_msgs.msg import BatteryState, JointState
from std_srvs.srv import SetBool, Trigger

from quad_attitude_control import interface as itf
from . import calibration as C
from . import motor_test as M
from . import protocol as P

APPLIED_NAMES = list(itf.ESC_APPLIED_NAMES)    # esc1..esc4, then the flags in bit order
# name: (default, low, high, unit, description)
SETUP_FLOATS = {
    'spinup_ramp_s': (1.0, P.RAMP_MIN_MS * 1e-3, P.RAMP_MAX_MS * 1e-3, 's',
                      'Spin-up ramp of the firmware: the pulse ceiling rises from the stop to '
                      'the maximum pulse over this time after each arming (sent at connect).'),
    'battery_min_v': (0.0, 0.0, 60.0, 'V', 'The board refuses to arm below this battery '
                      'voltage (A0 divider); 0 switches the battery sense off.'),
    'battery_warn_v': (0.0, 0.0, 60.0, 'V', 'Below this the bridge warns (diagnostics WARN).'),
    'motor_test.pulse_us': (1200.0, 1050.0, float(M.MAX_PULSE_US), 'us',
                            'Pulse of the motor under test (capped at 1300 us).'),
    'motor_test.duration_s': (1.5, 0.3, M.MAX_DURATION_S, 's',
                              'Longest spin of each motor (it stops early once the stand '
                              'has tilted enough to judge).'),
}
REQUEST_TIMEOUT_S = 3.0


class StandSetup:
    """Mixin of SerialBridge: call _init_setup(group) at the end of its __init__."""

    def _init_setup(self, group):
        for name, (default, low, high, unit, text) in SETUP_FLOATS.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                description=f'{text} [{unit}]', floating_point_range=[
                    FloatingPointRange(from_value=low, to_value=high)]))
        names = ', '.join(f'{i} {n}' for i, n in enumerate(C.ORIENTATION_NAMES))
        self.declare_parameter('imu_orientation', -1, ParameterDescriptor(
            description='IMU mounting, sent to the board and stored in its EEPROM: -1 keeps '
                        'the stored one; ' + names,
            integer_range=[IntegerRange(from_value=-1, to_value=7, step=1)]))
        self.declare_parameter('motor_test.motors', [1, 2, 3, 4], ParameterDescriptor(
            description='Motors the motor test spins, in this order (1..4).'))
        self.add_on_set_parameters_callback(self._check_setup_params)
        self.add_post_set_parameters_callback(self._setup_params_set)
        self.link.configure(replace(self.link.config,
                                    battery_min_v=self.get_parameter('battery_min_v').value))
        for name in ('spinup_ramp_s', 'imu_orientation'):
            self.link.settings[name] = self.get_parameter(name).value
        self._group = group
        self._test_sink = None
        self.applied_pub = self.create_publisher(JointState, itf.ESC_APPLIED_TOPIC, 10)
        self.battery_pub = self.create_publisher(BatteryState, itf.BATTERY_TOPIC, 10)
        services = [
            (SetBool, '~/esc_calibration/start', self._on_esc_cal_start),
            (Trigger, '~/esc_calibration/confirm', self._on_esc_cal_confirm),
            (Trigger, '~/esc_calibration/abort', self._on_esc_cal_abort),
            (Trigger, '~/imu/calibrate_gyro', self._on_gyro_cal),
            (Trigger, '~/imu/calibrate_level', self._on_level_cal),
            (Trigger, '~/imu/read', self._on_imu_read),
            (Trigger, '~/imu/clear', self._on_imu_clear),
            (Trigger, '~/motor_test', self._on_motor_test),
        ]
        for srv_type, name, callback in services:
            self.create_service(srv_type, name, callback, callback_group=group)

    # ---- parameters -----------------------------------------------------------------------
    def _check_setup_params(self, params):
        for prm in params:
            if prm.name in ('spinup_ramp_s', 'imu_orientation'):
                reason = self._board_busy_reason(prm.name)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
            if prm.name == 'motor_test.motors':
                motors = list(prm.value)
                if not motors or any(m not in (1, 2, 3, 4) for m in motors) \
                        or len(set(motors)) != len(motors):
                    return SetParametersResult(successful=False, reason=(
                        'motor_test.motors takes distinct motor numbers 1..4, e.g. [1, 2, 3, 4].'))
        return SetParametersResult(successful=True)

    def _board_busy_reason(self, name):
        """Return why the board would refuse a new `name` now ('' when it would take it)."""
        link = self.link
        if link.armed or link.arming or link.test_esc is not None:
            return (f'{name} cannot change while armed or in a motor test (the board refuses '
                    'it): disarm first.')
        st = link.status
        if name == 'imu_orientation' and st is not None and st.mode != P.MODE_FLIGHT:
            return (f'{name} cannot change during a calibration '
                    f'({P.MODE_NAMES.get(st.mode, st.mode)}): wait for it to end or abort it.')
        return ''

    def _setup_params_set(self, params):
        """Hand new settings to the link: its tick sends them until the board shows them."""
        with self.lock:
            for prm in params:
                if prm.name == 'battery_min_v':
                    self.link.configure(replace(self.link.config, battery_min_v=prm.value))
                if prm.name in ('spinup_ramp_s', 'imu_orientation'):
                    self.link.settings[prm.name] = prm.value
        self._wake.set()

    # ---- what the board applied ------------------------------------------------------------
    def _publish_applied(self, t, stamp):
        """Publish the pulses and flags of one telemetry frame (serial thread)."""
        msg = JointState()
        msg.header.stamp = stamp
        msg.header.frame_id = itf.FRAME_ID
        msg.name = APPLIED_NAMES
        msg.effort = [float(u) for u in t.esc_us] + [float(bool(t.flags & (1 << b)))
                                                     for b in range(8)]
        self.applied_pub.publish(msg)
        if self._test_sink is not None:
            self._test_sink.append(t)

    def _publish_battery(self):
        st = self.link.status
        if st is None or not st.status & P.ST_BATTERY:
            return None
        volts = st.vbat_mv * 1e-3
        msg = BatteryState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.voltage = volts
        msg.present = True
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        warn = self.get_parameter('battery_warn_v').value
        msg.power_supply_health = (BatteryState.POWER_SUPPLY_HEALTH_DEAD
                                   if volts < self.link.config.battery_min_v else
                                   BatteryState.POWER_SUPPLY_HEALTH_GOOD if volts >= warn else
                                   BatteryState.POWER_SUPPLY_HEALTH_UNSPEC_FAILURE)
        self.battery_pub.publish(msg)
        return volts < warn

    # ---- waiting without blocking the executor ---------------------------------------------
    async def _sleep(self, seconds):
        future = Future()
        timer = None

        def fire():
            timer.cancel()
            if not future.done():
                future.set_result(True)
        timer = self.create_timer(seconds, fire, callback_group=self._group)
        await future
        self.destroy_timer(timer)

    async def _ask(self, code, arg=0, value=0, timeout_s=REQUEST_TIMEOUT_S, final=True):
        """Send a REQUEST; return (its Status answer or None, sentence); final: not BUSY."""
        if self.ser is None:
            return None, 'the serial port is not open'
        with self.lock:
            req_id = self.link.request(code, arg, value)
        self._wake.set()        # the tick thread sends it (and again until it is answered)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            st = self.link.request_result(req_id, final)
            if st is not None:
                return st, P.RESULTS.get(st.req_result, f'result {st.req_result}')
            if self.link.request_failed(req_id):
                break
            await self._sleep(0.02)
        return None, 'the board did not answer (old firmware? reflash it: docs/stand_setup.md)'

    # ---- ESC throttle-range calibration ----------------------------------------------------
    async def _on_esc_cal_start(self, request, response):
        if not request.data:
            response.success = False
            response.message = ('refused: call with data: true only when every propeller is '
                                'off the motors')
            return response
        st, text = await self._ask(P.REQ_ESC_CAL_START, P.PROPS_OFF, final=False)
        response.success = st is not None and st.req_result == P.RES_BUSY
        if st is None:
            text = await self._esc_cal_unanswered(text)
        response.message = ('maximum pulse on all four ESC outputs: now connect the ESC '
                            'battery, wait for the ESC tones, then call '
                            '~/esc_calibration/confirm' if response.success else text)
        self.get_logger().warning(f'ESC calibration start: {response.message}')
        return response

    async def _esc_cal_unanswered(self, text):
        """Leave the board in a known state after an unanswered start: abort, say what it does."""
        st, _ = await self._ask(P.REQ_ESC_CAL_ABORT)
        t = self.link.last
        pins = 'its telemetry shows %s us' % ', '.join(str(u) for u in t.esc_us) if t \
            else 'no telemetry'
        done = 'abort confirmed' if st is not None else 'abort not confirmed either'
        return f'{text}; ESC calibration abort sent ({done}; {pins})'

    async def _on_esc_cal_confirm(self, request, response):
        st, text = await self._ask(P.REQ_ESC_CAL_LOW, final=False)
        response.success = st is not None and st.req_result == P.RES_BUSY
        if not response.success:
            response.message = text if st is not None else await self._esc_cal_unanswered(text)
            return response
        deadline = time.monotonic() + 6.0       # the board holds the minimum 4 s
        while time.monotonic() < deadline:
            st = self.link.status
            if self.link.cal_abort_reason:
                response.success = False
                response.message = self.link.cal_abort_reason
                return response
            if st is not None and st.mode == P.MODE_FLIGHT:
                response.message = ('minimum pulse held 4 s: the ESCs have their throttle '
                                    'range; the board is disarmed')
                return response
            await self._sleep(0.05)
        response.success = False
        response.message = 'the board did not leave the ESC calibration in time'
        return response

    async def _on_esc_cal_abort(self, request, response):
        st, text = await self._ask(P.REQ_ESC_CAL_ABORT)
        response.success = st is not None and st.req_result == P.RES_OK
        response.message = 'ESC calibration aborted: stop pulse' if response.success else text
        return response

    # ---- IMU calibration ---------------------------------------------------------------------
    async def _imu_cal(self, code, response, what):
        st, text = await self._ask(code, timeout_s=4.0)
        response.success = st is not None and st.req_result == P.RES_OK
        response.message = f'{what} stored in the EEPROM: {self._imu_text(st)}' \
            if response.success else text
        return response

    async def _on_gyro_cal(self, request, response):
        return await self._imu_cal(P.REQ_GYRO_CAL, response, 'gyro bias')

    async def _on_level_cal(self, request, response):
        return await self._imu_cal(P.REQ_LEVEL_CAL, response, 'level trim')

    async def _on_imu_clear(self, request, response):
        st, text = await self._ask(P.REQ_CLEAR_CAL)
        response.success = st is not None and st.req_result == P.RES_OK
        response.message = 'stored IMU calibration erased' if response.success else text
        return response

    async def _on_imu_read(self, request, response):
        st, text = await self._ask(P.REQ_STATUS)
        response.success = st is not None
        response.message = self._imu_text(st) if st is not None else text
        return response

    @staticmethod
    def _imu_text(st):
        if st is None:
            return 'no answer'
        stored = 'stored (version %d, CRC ok)' % C.VERSION if st.status & P.ST_CAL_STORED \
            else 'EEPROM record corrupt (ignored)' if st.status & P.ST_CAL_CORRUPT \
            else 'nothing stored'
        bias = ', '.join('%.4f' % b for b in st.gyro_bias)
        gyro = 'calibrated' if st.status & P.ST_GYRO_CAL else 'measured at boot'
        level = ('%.2f, %.2f deg' % tuple(v * 57.29578 for v in st.trim)
                 if st.status & P.ST_LEVEL_CAL else 'none')
        return (f'{stored}; gyro bias [{bias}] rad/s ({gyro}); level trim roll, pitch '
                f'{level}; orientation {st.orientation} '
                f'({C.ORIENTATION_NAMES[st.orientation % 8]})')

    # ---- motor test --------------------------------------------------------------------------
    async def _on_motor_test(self, request, response):
        motors = list(self.get_parameter('motor_test.motors').value)
        pulse = self.get_parameter('motor_test.pulse_us').value
        duration = self.get_parameter('motor_test.duration_s').value
        with self.lock:
            ok, reason = self.link.request_arm(time.monotonic(), test=True)
        self._wake.set()        # the tick thread sends the arming edge now
        if not ok:
            response.success, response.message = False, f'refused: {reason}'
            return response
        self.get_logger().warning(f'Motor test: motors {motors} at {pulse:.0f} us, '
                                  f'up to {duration:.1f} s each. Stand clear.')
        try:
            results = await self._run_motor_test(motors, pulse, duration)
        finally:
            with self.lock:
                self.link.end_test()
                self._write(self.link.stop_frame(time.monotonic()))   # before the reply
            self._wake.set()
            self._test_sink = None
        if isinstance(results, str):
            response.success, response.message = False, results
        else:
            response.success, response.message = M.summary(results)
        self.get_logger().info(f'Motor test: {response.message}')
        return response

    async def _run_motor_test(self, motors, pulse, duration):
        deadline = time.monotonic() + self.arm_timeout_s
        while not self.link.armed:
            if time.monotonic() > deadline or not (self.link.arming or self.link.armed):
                return f'the board did not arm for the test: {self.link.disarm_reason}'
            await self._sleep(0.02)
        results = []
        for motor in motors:
            await self._settle()                      # the last push may still be moving it
            base = await self._collect(0.3)
            with self.lock:
                self.link.set_test(motor, pulse)      # the others at esc_stop_us
            spin = await self._collect(duration, stop_at_tilt=True)
            with self.lock:
                self.link.set_test()
            if not self.link.armed:
                return f'the test stopped at motor {motor}: {self.link.disarm_reason}'
            results.append(M.classify(motor, M.response([t[4:7] for t in base],
                                                        [t[4:7] for t in spin])))
        return results

    async def _settle(self, still_rad_s=0.1, seconds=0.2, timeout_s=3.0):
        """Wait until every rate stays below still_rad_s for `seconds` (at most timeout_s)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and self.link.armed:
            frames = await self._collect(seconds)
            if frames and all(max(abs(v) for v in t[4:7]) < still_rad_s for t in frames):
                return

    async def _collect(self, seconds, stop_at_tilt=False):
        """Return the Telemetry frames of the next `seconds` (early at the judging tilt)."""
        sink = self._test_sink = []
        end = time.monotonic() + seconds
        while time.monotonic() < end and self.link.armed:
            await self._sleep(0.02)
            if stop_at_tilt:
                d = M.response([], [t[4:7] for t in sink])
                if max(abs(d[0]), abs(d[1])) >= 2 * M.TILT_WINDOW_RAD:
                    break
        self._test_sink = None
        return list(sink)
