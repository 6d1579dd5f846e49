"""
The bridge's link supervisor: frames in, safety decisions and commands out (pure, no rclpy).

The node feeds it received bytes, /esc_command arrivals, arm requests and the time; it returns
what to publish and which command frame to write. All times are time.monotonic() seconds.

Safety rules (docs/serial_protocol.md, "Safety"):
- /esc_command (issue 23): `esc_command` takes the pulses in esc1..esc4 order (the node maps
  them by joint name, command_check.by_name); a non-finite value or one outside
  [800, 2200] us (command_check) is a fault, like a message the node refuses (`command_fault`):
  armed or arming, the bridge disarms (latched) and writes the stop frame at once; disarmed,
  the fault is counted; arming is refused while the newest command is a refused one. The
  fault stays in the diagnostics until the next confirmed arming.
- battery in flight (issue 23): armed, the first STATUS below battery_min_v starts the grace
  period battery_land_grace_s (seen by the next tick; a notice for the log); after it the
  pulses are capped (`_clamp`) by a ceiling that falls from the highest commanded pulse at
  LAND_RATE_US_S, and when it reaches esc_min_us the bridge disarms ('... landed'). A started
  countdown is latched until disarm (a pack that sags under load and recovers when the motors
  slow is still low).
- disarmed, every command sent is the stop pulse with the arm flag 0 (which also primes the
  firmware's arming edge);
- arming is refused with a reason unless the link is up, telemetry is fresh, the board has
  echoed a recent command (no echo yet is not fresh), the IMU is ok, the attitude is inside
  the arm limits and /esc_command is fresh; then one stop-pulse command with the arm flag set
  is the edge the firmware arms on;
- armed, an /esc_command older than command_timeout_s, telemetry older than
  telemetry_timeout_s, no echo of a command for as long, the port going away, a HELLO (the
  board restarted) or the firmware reporting itself disarmed disarm the bridge (latched:
  re-arming is an explicit request). The timeouts are bounds on the board's stop pulse, from
  the last good frame: the bridge acts STOP_LEAD_S before them (`next_deadline` says when);
- armed, a command goes out per /esc_command and, if none came for RESEND_S, the last one is
  sent again (the board holds it anyway), so the board's watchdog sees 50 Hz while the
  controller is late; the command timeout still counts from the last /esc_command.
- an exception in the node's tick or serial thread (`thread_fault`, issue 23) disarms at once
  (latched, also a motor test) and writes the stop frame; the thread goes on; counted and in
  the diagnostics (`internal_fault`) until the next confirmed arming.
- `configure` takes new limits at once: the next frame obeys them.
- before propellers spin: arming is also refused while the kill input is latched, during an
  ESC or IMU calibration, below the battery floor and while the board has not confirmed (in
  its STATUS) the battery floor, spin-up ramp and mounting asked for (`settings`; the tick
  sends them again until it does); a motor test (`request_arm(test=True)`) arms without the
  controller and sends its own pulses (`set_test`: the motor under test at its test pulse,
  capped at motor_test.MAX_PULSE_US, every other one at esc_stop_us, whatever esc_min_us)
  every KEEPALIVE_S instead of /esc_command, under the same telemetry and echo checks (no
  /esc_command timeout); `next_deadline` includes its sends. Any disarm by `tick` writes the
  stop command at once (not at the next keepalive).
- requests: `request()` queues a REQUEST with its own 16-bit id (a counter of its own, not the
  frames' 8-bit SEQ); the tick sends one request at a time, again every REQUEST_RESEND_S with
  the same id until a STATUS answers that id (the board answers a repeated id without running
  it again), and gives up after REQUEST_GIVE_UP_S. Every STATUS answering a request is kept
  for it (`request_result(id)`), so a later STATUS of another request cannot hide it.
- ESC calibration: while the board is in (or was asked to enter) an ESC calibration, telemetry
  older than telemetry_timeout_s - SETUP_STOP_LEAD_S aborts it (the motor test's telemetry check,
  too, acts SETUP_STOP_LEAD_S early): the ESC_CAL_ABORT request goes out
  first and the keepalives stop (the firmware's own rules end it within 100 ms of the last
  telemetry frame this bridge acknowledged, and its comms watchdog 100 ms after the last
  keepalive); every command frame acknowledges the last telemetry frame received (`tel_seq`).
"""
import collections
from dataclasses import dataclass
import math
import random
import statistics

from quad_attitude_control import command_check as CC

from . import protocol as P
from .motor_test import MAX_PULSE_US

KEEPALIVE_S = 0.02   # disarmed: the stop command at 50 Hz, as the link budget assumes
LAND_RATE_US_S = 500.0   # battery landing: the pulse ceiling falls this fast [us/s]
RESEND_S = 0.022     # armed: the last command again when no /esc_command came for this long
ARMING_REPEAT_S = 0.01   # arming: the arming edge repeated until the firmware confirms it
# A timeout bounds the board's stop pulse after the last good frame: the bridge disarms this
# much earlier, for the telemetry frame's wire time (2.9 ms), the stop command's (1.4 ms) and
# its own wake-up and write (~10 ms on a loaded machine, see bench_serial).
STOP_LEAD_S = 0.015
# The set-up procedures (motor test, ESC calibration) act 10 ms earlier still: nothing flies on
# them, so a stop for a telemetry hiccup costs a rerun, and the margin covers the scheduler's
# late wake-ups of a loaded PC (issue 23: 2 of 29 test stops over 100 ms at load 14 with 15 ms).
# Only the telemetry age: the echo check keeps STOP_LEAD_S (at 25 ms it stopped tests at load 15).
SETUP_STOP_LEAD_S = 0.025
REQUEST_RESEND_S = 0.1   # a request not answered in this time goes out again (same id)
REQUEST_GIVE_UP_S = 3.0  # ... until this long after it was first sent
SETTING_RESEND_S = 0.3   # a setting the board's STATUS does not show yet is sent again
# The board's settings the bridge reconciles: name -> (REQUEST code, STATUS field).
SETTINGS = {'battery_min_v': (P.REQ_BATTERY, 'vbat_min_mv'),
            'spinup_ramp_s': (P.REQ_RAMP_MS, 'ramp_ms'),
            'imu_orientation': (P.REQ_ORIENTATION, 'orientation')}


@dataclass
class PendingRequest:
    """A REQUEST waiting for the STATUS that answers its id."""

    req_id: int
    code: int
    arg: int
    value: int
    t_first: float = None       # first sent [s] (None: not yet)
    t_sent: float = None        # last sent [s]
    sends: int = 0


@dataclass
class LinkConfig:
    """Limits of the link supervisor (defaults in config/serial_bridge.yaml)."""

    telemetry_timeout_s: float = 0.1
    command_timeout_s: float = 0.1
    esc_min_us: float = 1000.0
    esc_max_us: float = 2000.0
    esc_stop_us: float = 1000.0
    arm_max_tilt_rad: float = 0.5236
    battery_min_v: float = 0.0      # 0: no battery floor
    battery_land_grace_s: float = 5.0   # armed below the floor: land after this long


def _p99(values):
    if not values:
        return 'nan'
    ordered = sorted(values)
    return '%.2f' % ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]


class LinkSupervisor:
    """Counters, telemetry freshness, arming state and the next command of one serial link."""

    def __init__(self, config=None):
        """Start with the port closed and everything disarmed."""
        self.config = config or LinkConfig()
        self.parser = P.Parser()
        self.rx_seq = P.SequenceCounter()
        self.tx_seq = 0
        self.connected = False
        self.armed = False
        self.arming = False
        self.hello = None
        self.last = None            # last Telemetry
        self.last_rx_s = None
        self.last_esc = None        # (time, esc_us tuple) of the last /esc_command
        self.disarm_reason = 'boot'
        self.unknown_frames = 0
        self.reconnects = 0
        self.opens = 0
        self.hellos = 0
        self.esc_faults = 0         # /esc_command messages refused (names, count, values)
        self.esc_fault = None       # why the last one was refused; cleared by the next arming
        self.esc_refused = False    # the newest /esc_command was refused
        self.thread_faults = 0      # exceptions caught in the node's tick / serial threads
        self.thread_fault_reason = None     # the last one; cleared by the next arming
        self.battery_low_s = None   # armed: when a STATUS first read below battery_min_v
        self.landing_s = None       # when the battery landing (ramp-down) began
        self._land_from_us = 0.0    # the ceiling's start: the highest commanded pulse [us]
        self._land_cap_us = 0.0     # landing: the ceiling at the last check [us]
        self.notices = []           # (level, sentence) for the node's log, taken by the node
        self._sent = {}             # command seq -> send time, for the round-trip latency
        self.latencies_ms = []
        self._keepalive_s = -1.0
        self.echo_s = None          # last round trip: command written -> telemetry echoing it
        self.echo_rx_s = None       # when that echo arrived (None: no echo on this link yet)
        self._tx_s = None           # when the last command frame was made
        self._board_seq = None      # cmd_seq of the previous telemetry frame
        self.tx_gaps_ms = []        # armed: time between consecutive command frames [ms]
        self.resends = 0
        self.sim_resets = 0
        self.status = None          # last Status frame of the board
        self.status_rx_s = None
        self._req_id = random.randrange(1, 0x10000)  # the next request id (0 is never used)
        self._queue = collections.deque()   # PendingRequest, the head in flight
        self._codes = {}            # request id -> code, of the last 64 requests
        self.replies = {}           # request id -> the latest Status answering it
        self.unanswered = set()     # request ids given up
        self.request_resends = 0
        self.tel_seq = 0            # SEQ of the last telemetry frame (each command acks it)
        self.test_esc = None        # motor test: the pulses to send (None: no test)
        self._test = (0, 0.0)       # motor test: (motor 1..4 or 0, its pulse [us])
        # The board settings asked for: name -> wanted STATUS value (None: not asked).
        self.settings = {name: None for name in SETTINGS}
        self._setting_sent = {}     # name -> when it was last queued
        self.esc_cal = False        # an ESC calibration asked for or running on the board
        self._esc_cal_seen = False  # ... and its telemetry flag seen
        self.cal_abort_reason = ''  # why the bridge aborted the last ESC calibration
        self._cal_abort = False     # the bridge ended it: abort whatever the board still runs

    # ---- port ----------------------------------------------------------------------------
    def port_opened(self, now_s):
        """Start a fresh link on a (re)opened port: parser and sequences reset, disarmed."""
        self.opens += 1
        self.reconnects = self.opens - 1
        self.connected = True
        self.parser.reset()
        self.rx_seq.reset()
        self.last = None
        self.last_rx_s = None
        self._forget_echoes()
        self._disarm('port reopened')

    def _forget_echoes(self):
        # A new port or a restarted board: its cmd_seq says nothing about commands sent before.
        self._sent.clear()
        self.echo_s = None
        self.echo_rx_s = None
        self._board_seq = None

    def configure(self, config):
        """Take new limits (a LinkConfig) at once: the next frame and the next check use them."""
        self.config = config

    def port_lost(self):
        """Disarm (latched): the port vanished or failed."""
        self.connected = False
        self._disarm('port lost')

    # ---- received bytes ------------------------------------------------------------------
    def receive(self, data, now_s):
        """Feed bytes; return the list of Telemetry messages to publish."""
        out = []
        for frame in self.parser.feed(data):
            msg = P.decode(frame)
            if isinstance(msg, P.Hello):
                self._on_hello(msg)
            elif isinstance(msg, P.Telemetry):
                self.rx_seq.update(frame.seq)
                self.tel_seq = frame.seq
                self._on_telemetry(msg, now_s)
                out.append(msg)
            elif isinstance(msg, P.Status):
                self.rx_seq.update(frame.seq)
                self._on_status(msg, now_s)
            else:
                self.unknown_frames += 1
        return out

    def _on_hello(self, msg):
        self.hello = msg
        self.hellos += 1
        self.rx_seq.reset()
        self._forget_echoes()
        self._disarm('board restarted (HELLO)')

    def _on_status(self, msg, now_s):
        self.status, self.status_rx_s = msg, now_s
        code = self._codes.get(msg.req_id)
        if code is None or code != msg.req_code:
            return
        self.replies[msg.req_id] = msg
        final = msg.req_result != P.RES_BUSY
        if code == P.REQ_ESC_CAL_ABORT or (code == P.REQ_ESC_CAL_START and final
                                           and msg.mode == P.MODE_FLIGHT):
            self.esc_cal = self._esc_cal_seen = False

    def _on_telemetry(self, msg, now_s):
        self.last = msg
        self.last_rx_s = now_s
        if msg.flags & P.FLAG_ESC_CAL:
            self._esc_cal_seen = True
            if self._cal_abort and not self._pending(P.REQ_ESC_CAL_ABORT):
                self._queue.appendleft(self._new_request(P.REQ_ESC_CAL_ABORT))
        elif self._esc_cal_seen:
            self.esc_cal = self._esc_cal_seen = False
        # An echo is a cmd_seq the board moved to: a board that never changes it (a frozen or
        # never-echoing one, or one booted at 0) never matches a command by chance.
        moved = self._board_seq is not None and msg.cmd_seq != self._board_seq
        self._board_seq = msg.cmd_seq
        sent = self._sent.pop(msg.cmd_seq, None) if moved else None
        if sent is not None:
            self.echo_s = now_s - sent
            self.echo_rx_s = now_s
            self.latencies_ms.append(self.echo_s * 1e3)
            del self.latencies_ms[:-500]
        if self.arming and msg.armed:
            self.arming = False
            self.armed = True
            self.esc_fault = self.thread_fault_reason = None
        elif self.armed and not msg.armed:
            reason = 'firmware watchdog tripped' if msg.flags & P.FLAG_WD_TRIPPED else \
                'hardware kill input latched' if msg.flags & P.FLAG_KILLED else \
                'firmware reports disarmed'
            self._disarm(reason)

    # ---- commands --------------------------------------------------------------------------
    def esc_command(self, esc_us, now_s):
        """
        Record one /esc_command, pulses of esc1..esc4 [us]; return the frame to write or None.

        A non-finite value or one outside [PULSE_MIN_US, PULSE_MAX_US] is a fault
        (`command_fault`: armed, the stop frame is returned); a valid one is capped to
        [esc_min_us, esc_max_us].
        """
        problem = CC.value_problem(esc_us, CC.PULSE_MIN_US, CC.PULSE_MAX_US)
        if problem:
            return self.command_fault(problem, now_s)
        self.esc_refused = False
        self.last_esc = (now_s, tuple(esc_us))
        if not self.armed or self.test_esc is not None:
            return None
        return self._command(self._clamp(esc_us), True, now_s)

    def command_fault(self, reason, now_s):
        """
        Count an /esc_command that cannot be flown; return the stop frame to write (or None).

        Armed (not in a motor test) or arming: disarmed at once, latched, with the reason.
        """
        self.esc_faults += 1
        self.esc_fault = reason
        self.esc_refused = True
        if self.test_esc is not None or not (self.armed or self.arming):
            return None
        self._disarm('/esc_command fault: ' + reason)
        return self.stop_frame(now_s)

    def thread_fault(self, reason, now_s):
        """
        Count an exception in the node's tick or serial thread; return the stop frame (or None).

        Whatever the state (armed, arming, a motor test): disarmed at once, latched, with the
        reason; the thread goes on (keepalives, timeouts) and re-arming is an explicit ~/arm.
        """
        self.thread_faults += 1
        self.thread_fault_reason = reason
        self._disarm('internal fault: ' + reason)
        return self.stop_frame(now_s)

    def _land_ceiling(self, now_s):
        return self._land_from_us - LAND_RATE_US_S * max(now_s - self.landing_s, 0.0)

    # ---- battery in flight -----------------------------------------------------------------
    def _battery_rule(self, now_s):
        """Armed, not testing: the battery landing; return the disarm reason once landed."""
        if not self.armed or self.test_esc is not None:
            return None
        self._battery_check()
        return self._landing(now_s) if self.battery_low_s is not None else None

    def _battery_check(self):
        """Start the landing countdown at the first STATUS below battery_min_v."""
        c, st = self.config, self.status
        if (st is None or c.battery_min_v <= 0.0 or self.battery_low_s is not None
                or not st.status & P.ST_BATTERY or not st.vbat_mv
                or st.vbat_mv * 1e-3 >= c.battery_min_v):
            return
        self.battery_low_s = self.status_rx_s
        text = ('battery %.2f V is below battery_min_v %.2f V in flight: the stand lands '
                '(ramp-down, then disarm) in %.1f s')
        self.notices.append(('warning', text % (st.vbat_mv * 1e-3, c.battery_min_v,
                                                c.battery_land_grace_s)))

    def _landing(self, now_s):
        """Run the battery landing; return the disarm reason once landed (else None)."""
        c = self.config
        if self.landing_s is None:
            start = self.battery_low_s + c.battery_land_grace_s
            if now_s < start:
                return None
            self._land_from_us = max(self._clamp(self.last_esc[1])) if self.last_esc \
                else c.esc_min_us       # (before landing_s: _clamp without the ceiling)
            self.landing_s = start
            self.notices.append(('error', 'battery below battery_min_v %.2f V for %.1f s: '
                                 'landing, the pulses ramp down to %.0f us' % (
                                     c.battery_min_v, c.battery_land_grace_s, c.esc_min_us)))
        self._land_cap_us = self._land_ceiling(now_s)
        if self._land_cap_us > c.esc_min_us:
            return None
        return 'battery below battery_min_v %.2f V: landed' % c.battery_min_v

    def _land_deadline(self):
        c = self.config
        if self.landing_s is None:
            return self.battery_low_s + c.battery_land_grace_s
        return self.landing_s + max(self._land_from_us - c.esc_min_us, 0.0) / LAND_RATE_US_S

    def _battery_state(self, now_s):
        if self.config.battery_min_v <= 0.0:
            return 'off'
        if self.battery_low_s is None:
            return 'ok'
        if self.landing_s is None:
            return 'low: landing in %.1f s' % max(self._land_deadline() - now_s, 0.0)
        return 'landing'

    def take_notices(self):
        """Return and forget the (level, sentence) notices for the log."""
        out, self.notices = self.notices, []
        return out

    def tick(self, now_s):
        """Run the timeouts; return (bytes to write or None, disarm reason or None)."""
        frame, reason = self._tick_commands(now_s)
        self._queue_settings(now_s)
        request = self._request_frame(now_s)
        if request is None:
            return frame, reason
        return (frame or b'') + request, reason

    def _tick_commands(self, now_s):
        c = self.config
        reason = self._stale_reason(now_s) if self.armed or self.arming else None
        if reason:
            self._disarm(reason)
            self._keepalive_s = -1.0    # the stop command now, not at the next keepalive
        if self.armed and self.test_esc is not None:
            # Motor test: the bridge's own pulses at 50 Hz (no /esc_command to follow).
            if now_s - self._keepalive_s < KEEPALIVE_S:
                return None, reason
            self._keepalive_s = now_s
            self.test_esc = self._test_pulses()     # under the limits in force now
            return self._command(self.test_esc, True, now_s), reason
        if self.armed:
            # Commands go out as /esc_command arrives; a late one is covered by a resend.
            if self._tx_s is not None and now_s - self._tx_s >= RESEND_S:
                self.resends += 1
                return self._command(self._clamp(self.last_esc[1]), True, now_s), None
            return None, reason
        if not self.connected:
            return None, reason
        if self._cal_blind(now_s):
            self._keepalive_s = now_s   # (the next look in one keepalive period)
            return None, reason     # ESC calibration, telemetry lost: aborted, no keepalive
        due = ARMING_REPEAT_S if self.arming else KEEPALIVE_S
        if now_s - self._keepalive_s < due:
            return None, reason
        self._keepalive_s = now_s
        return self._command((c.esc_stop_us,) * 4, self.arming, now_s), reason

    def _stale_reason(self, now_s):
        """Return why the link is not fit to fly now (None if it is), STOP_LEAD_S early."""
        c = self.config
        landed = self._battery_rule(now_s)
        if landed:
            return landed
        if self.last_rx_s is None or now_s - self.last_rx_s > c.telemetry_timeout_s - self._lead():
            return 'telemetry older than %.0f ms' % (c.telemetry_timeout_s * 1e3)
        if self.test_esc is None and (
                self.last_esc is None
                or now_s - self.last_esc[0] > c.command_timeout_s - STOP_LEAD_S):
            return '/esc_command older than %.0f ms' % (c.command_timeout_s * 1e3)
        return self._echo_problem(now_s)

    def _lead(self):
        """Return how long [s] before a telemetry timeout the bridge acts (set-up: earlier)."""
        return SETUP_STOP_LEAD_S if self.test_esc is not None or self.esc_cal else STOP_LEAD_S

    def next_deadline(self, now_s):
        """Return the monotonic time [s] by which `tick` must run again."""
        return min(self._command_deadline(now_s), self._request_deadline(now_s))

    def _command_deadline(self, now_s):
        c = self.config
        lead = c.telemetry_timeout_s - self._lead()
        if self.arming:
            return min(self._keepalive_s + ARMING_REPEAT_S, now_s + ARMING_REPEAT_S)
        if not self.armed:
            due = self._keepalive_s + KEEPALIVE_S
            if self.esc_cal and not self._cal_abort and self.last_rx_s is not None:
                due = min(due, self.last_rx_s + lead)     # the calibration's telemetry check
            return max(due, now_s + 0.001)
        if self.test_esc is not None:
            # Motor test: its next pulse frame; no /esc_command timeout.
            times = [self._keepalive_s + KEEPALIVE_S]
        else:
            times = [self._tx_s + RESEND_S if self._tx_s is not None else now_s]
            times.append(self.last_esc[0] + c.command_timeout_s - STOP_LEAD_S
                         if self.last_esc is not None else now_s)
            if self.battery_low_s is not None:
                times.append(self._land_deadline())
        times.append(self.last_rx_s + lead if self.last_rx_s is not None else now_s)
        echo_lead = c.telemetry_timeout_s - STOP_LEAD_S
        times.append(self.echo_rx_s + echo_lead if self.echo_rx_s is not None else now_s)
        return max(min(times), now_s + 0.0005)

    def stop_frame(self, now_s):
        """Return the stop command with the arm flag 0 to write now (None if no port)."""
        if not self.connected:
            return None
        self._keepalive_s = now_s
        return self._command((self.config.esc_stop_us,) * 4, False, now_s)

    def request_arm(self, now_s, test=False):
        """
        Return (accepted, reason); on acceptance the next tick sends the arming edge.

        test: arm for a motor test (no /esc_command needed; the bridge sends the pulses).
        """
        c = self.config
        t = self.last
        if not self.connected:
            return False, 'the serial port is not open'
        if t is None or now_s - self.last_rx_s > c.telemetry_timeout_s:
            return False, 'no telemetry in the last %.0f ms' % (c.telemetry_timeout_s * 1e3)
        echo = self._echo_problem(now_s)
        if echo:
            return False, echo
        if self.hello is not None and self.hello.protocol != P.PROTOCOL_VERSION:
            return False, ('the firmware speaks protocol %d, this bridge %d: flash the matching '
                           'firmware' % (self.hello.protocol, P.PROTOCOL_VERSION))
        if not t.imu_ok:
            return False, 'the firmware reports the IMU not ok'
        refusal = self._setup_refusal(t)
        if refusal:
            return False, refusal
        if abs(t.roll) > c.arm_max_tilt_rad or abs(t.pitch) > c.arm_max_tilt_rad:
            return False, ('attitude roll %.1f deg, pitch %.1f deg is outside the arm limit '
                           '%.1f deg' % (math.degrees(t.roll), math.degrees(t.pitch),
                                         math.degrees(c.arm_max_tilt_rad)))
        if test:
            if self.armed or self.arming:
                return False, 'armed: disarm (~/arm false) before a motor test'
            self.set_test()
        elif self.test_esc is not None:
            return False, 'a motor test is running'
        elif self.last_esc is None or now_s - self.last_esc[0] > c.command_timeout_s:
            return False, 'no /esc_command in the last %.0f ms: start the controller first' % (
                c.command_timeout_s * 1e3)
        elif self.esc_refused:
            return False, ('the last /esc_command was refused (%s): fix the controller, then '
                           're-arm' % self.esc_fault)
        if self.armed:
            return True, 'already armed'
        self.arming = True
        return True, 'arming'

    def _setup_refusal(self, t):
        """Return why the board's set-up state forbids arming now ('' when it does not)."""
        if t.flags & P.FLAG_KILLED:
            return 'the hardware kill input has latched: release it and reset the board'
        if t.flags & P.FLAG_ESC_CAL:
            return 'an ESC calibration is running'
        st = self.status
        if st is not None and st.mode == P.MODE_IMU_CAL:
            return 'an IMU calibration is running'
        floor = self.config.battery_min_v
        if floor > 0.0 and st is not None and st.vbat_mv and st.vbat_mv * 1e-3 < floor:
            return 'battery %.2f V is below battery_min_v %.2f V' % (st.vbat_mv * 1e-3, floor)
        return self._settings_refusal()

    def _settings_refusal(self):
        """Return why an unconfirmed board setting forbids arming ('' when none does)."""
        missing = self.unconfirmed()
        if not missing:
            return ''
        name, (want, have) = next(iter(missing.items()))
        scale = {'battery_min_v': 1e-3, 'spinup_ramp_s': 1e-3}.get(name, 1)
        shown = '%g' % (want * scale)
        board = 'no answer (no STATUS)' if have is None else '%g' % (have * scale)
        return (f'the board has not confirmed {name} {shown} (it reports {board}): the bridge '
                'keeps sending it; check the link and the firmware (protocol %d)'
                % P.PROTOCOL_VERSION)

    # ---- requests (calibration, settings) and the motor test ---------------------------------
    def _new_request(self, code, arg=0, value=0):
        rid = self._req_id
        self._req_id = rid % 0xFFFF + 1          # 1..65535, wrapping past 0
        self._codes[rid] = code
        if len(self._codes) > 64:
            self._codes.pop(next(iter(self._codes)))
            self.replies = {k: v for k, v in self.replies.items() if k in self._codes}
        if code == P.REQ_ESC_CAL_START:
            self.esc_cal, self._cal_abort, self.cal_abort_reason = True, False, ''
        return PendingRequest(rid, code, arg & 0xFF, max(0, min(0xFFFF, int(value))))

    def request(self, code, arg=0, value=0):
        """Queue a REQUEST; return its id (the tick sends it: wake it); see request_result."""
        pending = self._new_request(code, arg, value)
        self._queue.append(pending)
        return pending.req_id

    def request_result(self, req_id, final=True):
        """Return the Status answering request `req_id` (final: not RES_BUSY), else None."""
        st = self.replies.get(req_id)
        if st is None or (final and st.req_result == P.RES_BUSY):
            return None
        return st

    def request_failed(self, req_id):
        """Return True when request `req_id` was given up (never answered)."""
        return req_id in self.unanswered

    def _pending(self, code):
        return any(r.code == code for r in self._queue)

    def _request_frame(self, now_s):
        """Return the REQUEST frame to write now (the queue's head, sent or resent) or None."""
        q = self._queue
        while q and (q[0].req_id in self.replies or (
                q[0].t_first is not None and now_s - q[0].t_first > REQUEST_GIVE_UP_S)):
            done = q.popleft()
            if done.req_id not in self.replies:
                self.unanswered.add(done.req_id)
        if not q or not self.connected:
            return None
        head = q[0]
        if head.t_sent is not None and now_s - head.t_sent < REQUEST_RESEND_S:
            return None
        if head.t_sent is not None:
            self.request_resends += 1
        head.t_first = now_s if head.t_first is None else head.t_first
        head.t_sent = now_s
        head.sends += 1
        seq = self.tx_seq
        self.tx_seq = (seq + 1) & 0xFF
        return P.encode(P.Request(head.code, head.arg, head.value, head.req_id), seq)

    def _request_deadline(self, now_s):
        if not self._queue or not self.connected:
            return now_s + 1.0
        head = self._queue[0]
        if head.t_sent is None or head.req_id in self.replies:
            return now_s
        return max(min(head.t_sent + REQUEST_RESEND_S, head.t_first + REQUEST_GIVE_UP_S),
                   now_s + 0.0005)

    # ---- board settings: sent until the board's STATUS shows them ---------------------------
    def _wanted(self):
        """Return {name: (code, arg, value, STATUS value)} of the settings asked for."""
        out = {}
        floor = self.config.battery_min_v
        out['battery_min_v'] = (P.REQ_BATTERY, 0, round(floor * 1e3), round(floor * 1e3))
        ramp = self.settings['spinup_ramp_s']
        if ramp is not None:
            out['spinup_ramp_s'] = (P.REQ_RAMP_MS, 0, round(ramp * 1e3), round(ramp * 1e3))
        orientation = self.settings['imu_orientation']
        if orientation is not None and orientation >= 0:
            out['imu_orientation'] = (P.REQ_ORIENTATION, orientation, 0, orientation)
        return out

    def unconfirmed(self):
        """Return {name: (wanted, the board's value or None)} of settings the board lacks."""
        st = self.status
        out = {}
        for name, (_, _, _, want) in self._wanted().items():
            have = None if st is None else getattr(st, SETTINGS[name][1])
            if have != want:
                out[name] = (want, have)
        return out

    def _queue_settings(self, now_s):
        """Queue the settings the board's STATUS does not show (every SETTING_RESEND_S)."""
        if not self.connected or self.last_rx_s is None \
                or now_s - self.last_rx_s > self.config.telemetry_timeout_s:
            return
        wanted = self._wanted()
        busy = self.armed or self.arming or self.test_esc is not None or (
            self.last is not None and self.last.armed) or (
            self.status is not None and self.status.mode != P.MODE_FLIGHT)
        for name, (want, _) in self.unconfirmed().items():
            code, arg, value, _ = wanted[name]
            if code != P.REQ_BATTERY and busy:
                continue        # the board refuses a new ramp or mounting while armed
            if self._pending(code) or now_s - self._setting_sent.get(name, -1e9) \
                    < SETTING_RESEND_S:
                continue
            self._setting_sent[name] = now_s
            self.request(code, arg, value)

    # ---- ESC calibration: telemetry loss ends it ----------------------------------------------
    def _cal_blind(self, now_s):
        """Return True while an ESC calibration must not be kept alive (telemetry lost)."""
        if not self.esc_cal:
            return False
        lead = self.config.telemetry_timeout_s - SETUP_STOP_LEAD_S
        if self.last_rx_s is not None and now_s - self.last_rx_s <= lead:
            return False
        if not self._cal_abort:
            self._cal_abort = True
            self.cal_abort_reason = ('telemetry older than %.0f ms: ESC calibration aborted'
                                     % (self.config.telemetry_timeout_s * 1e3))
            # Nothing that would (re)start or continue it goes out after the abort.
            for r in [r for r in self._queue
                      if r.code in (P.REQ_ESC_CAL_START, P.REQ_ESC_CAL_LOW)]:
                self._queue.remove(r)
                self.unanswered.add(r.req_id)
            self._queue.appendleft(self._new_request(P.REQ_ESC_CAL_ABORT))
        return True

    # ---- motor test --------------------------------------------------------------------------
    def set_test(self, motor=0, pulse_us=0.0):
        """
        Set the motor test's pulses: `motor` (1..4, 0 for none) at pulse_us, the others stop.

        The test pulse is capped at motor_test.MAX_PULSE_US and esc_max_us; the others are
        esc_stop_us whatever esc_min_us (the firmware still ramps the pulses after arming).
        """
        self._test = (motor, pulse_us)
        self.test_esc = self._test_pulses()

    def _test_pulses(self):
        c = self.config
        motor, pulse = self._test
        top = min(float(MAX_PULSE_US), c.esc_max_us)
        test = min(max(pulse, c.esc_stop_us), top) if math.isfinite(pulse) else c.esc_stop_us
        return tuple(test if i + 1 == motor else c.esc_stop_us for i in range(4))

    def end_test(self):
        """End a motor test: disarmed, back to /esc_command."""
        self.test_esc = None
        self._test = (0, 0.0)
        self._disarm('motor test finished')

    def _echo_problem(self, now_s):
        """Return why the command round trip is not fresh (None if it is)."""
        # The echo waits up to one telemetry period (20 ms) at the board; allow for it.
        limit = self.config.telemetry_timeout_s + 0.02
        if self.echo_rx_s is None:
            return ('the board has not echoed any command yet (telemetry cmd_seq): no round '
                    'trip measured')
        # (the flight's lead: an echo waits for a command and a telemetry frame, it jitters more)
        if now_s - self.echo_rx_s > self.config.telemetry_timeout_s - STOP_LEAD_S:
            return 'the board echoed no command in the last %.0f ms (telemetry cmd_seq)' % (
                self.config.telemetry_timeout_s * 1e3)
        if self.echo_s > limit:
            return 'telemetry lags the commands by %.0f ms (round trip)' % (self.echo_s * 1e3)
        return None

    def disarm(self, reason='disarm requested'):
        """Disarm on request."""
        self._disarm(reason)

    def _disarm(self, reason):
        if self.armed or self.arming:
            self.disarm_reason = reason
        self.armed = False
        self.arming = False
        self.battery_low_s = self.landing_s = None

    def sim_reset(self):
        """Return the SIM_RESET frame (resets a virtual Arduino's stand; firmware ignores it)."""
        seq = self.tx_seq
        self.tx_seq = (seq + 1) & 0xFF
        self.sim_resets += 1
        return P.sim_reset_frame(seq)

    def _clamp(self, esc_us):
        c = self.config
        high = c.esc_max_us if self.landing_s is None else \
            max(min(self._land_cap_us, c.esc_max_us), c.esc_min_us)   # battery landing
        return tuple(min(max(u, c.esc_min_us), high) if math.isfinite(u)
                     else c.esc_stop_us for u in esc_us)

    def _command(self, esc_us, arm, now_s):
        seq = self.tx_seq
        self.tx_seq = (seq + 1) & 0xFF
        self._sent[seq] = now_s
        if arm and self.armed and self._tx_s is not None:
            self.tx_gaps_ms.append((now_s - self._tx_s) * 1e3)
            del self.tx_gaps_ms[:-500]
        self._tx_s = now_s
        if len(self._sent) > 64:
            self._sent.pop(next(iter(self._sent)))
        return P.encode(P.Command(esc_us, arm, self.tel_seq), seq)

    # ---- diagnostics -----------------------------------------------------------------------
    def state(self, now_s):
        """Return 'missing', 'waiting' (port open, no fresh telemetry) or 'up'."""
        if not self.connected:
            return 'missing'
        if self.last_rx_s is None or now_s - self.last_rx_s > self.config.telemetry_timeout_s:
            return 'waiting'
        return 'up'

    def counters(self, now_s):
        """Return the diagnostics key/values as an ordered dict of strings."""
        p = self.parser
        lat = self.latencies_ms
        age = 'inf' if self.last_rx_s is None else '%.1f' % ((now_s - self.last_rx_s) * 1e3)
        t = self.last
        return {
            'link_state': self.state(now_s),
            'armed': str(self.armed),
            'disarm_reason': self.disarm_reason,
            'frames_ok': str(p.frames_ok),
            'crc_errors': str(p.crc_errors),
            'bad_length': str(p.bad_length),
            'bytes_skipped': str(p.bytes_skipped),
            'unknown_frames': str(self.unknown_frames),
            'sequence_gaps': str(self.rx_seq.gaps),
            'frames_lost': str(self.rx_seq.lost),
            'telemetry_age_ms': age,
            'command_echo_ms_median': '%.2f' % statistics.median(lat) if lat else 'nan',
            'command_echo_ms_max': '%.2f' % max(lat) if lat else 'nan',
            # Armed, the time between command frames (50 Hz: 20 ms) over the last 500.
            'command_period_ms_p99': _p99(self.tx_gaps_ms),
            'command_period_ms_max': '%.2f' % max(self.tx_gaps_ms) if self.tx_gaps_ms else 'nan',
            'command_resends': str(self.resends),
            'reconnects': str(self.reconnects),
            'hellos': str(self.hellos),
            'sim_resets': str(self.sim_resets),
            'firmware': ('%d.%d (protocol %d)' % (self.hello.fw_major, self.hello.fw_minor,
                                                  self.hello.protocol) if self.hello else '?'),
            'imu_ok': str(bool(t and t.imu_ok)),
            'firmware_watchdog_tripped': str(bool(t and t.flags & P.FLAG_WD_TRIPPED)),
            'esc_command_faults': str(self.esc_faults),
            'esc_command_fault': self.esc_fault or 'none',
            'internal_faults': str(self.thread_faults),
            'internal_fault': self.thread_fault_reason or 'none',
            'battery_failsafe': self._battery_state(now_s),
            **self._setup_counters(t),
        }

    def _setup_counters(self, t):
        st = self.status
        missing = self.unconfirmed()
        out = {'kill_latched': str(bool(t and t.flags & P.FLAG_KILLED)),
               'esc_calibration': str(bool(t and t.flags & P.FLAG_ESC_CAL)),
               'esc_calibration_aborted': self.cal_abort_reason or 'no',
               'imu_calibration_stored': str(bool(t and t.flags & P.FLAG_IMU_CAL)),
               'request_resends': str(self.request_resends),
               'requests_unanswered': str(len(self.unanswered)),
               'settings_unconfirmed': ', '.join(missing) or 'none'}
        if st is not None:
            out.update({
                'board_mode': P.MODE_NAMES.get(st.mode, str(st.mode)),
                'spinup_ramp_ms': str(st.ramp_ms),
                'imu_orientation': str(st.orientation),
                'imu_calibration_corrupt': str(bool(st.status & P.ST_CAL_CORRUPT)),
                'battery_v': ('%.2f' % (st.vbat_mv * 1e-3) if st.status & P.ST_BATTERY
                              else 'not sensed')})
        return out
