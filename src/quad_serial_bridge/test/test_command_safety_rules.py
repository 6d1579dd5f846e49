"""The command path's rules without ROS (issue 23 items 6, 7, 11): command_check and link.py."""
import math

from quad_attitude_control import command_check as CC
import pytest

from quad_serial_bridge import protocol as P
from quad_serial_bridge.firmware_logic import FirmwareLogic
from quad_serial_bridge.link import LAND_RATE_US_S, LinkConfig, LinkSupervisor, RESEND_S
from test_link import _command, _link, _telemetry, FLAGS


# ---- names and values ------------------------------------------------------------------------
def test_efforts_are_taken_by_joint_name_whatever_their_order():
    esc, problem = CC.by_name(['esc4', 'esc3', 'esc2', 'esc1'], [1400.0, 1300.0, 1200.0, 1100.0])
    assert problem is None and esc == (1100.0, 1200.0, 1300.0, 1400.0)


@pytest.mark.parametrize('names, efforts, words', [
    (['esc1', 'esc2', 'esc3', 'esc5'], [1000.0] * 4, "unknown joint name(s) 'esc5'"),
    (['esc1', 'esc1', 'esc3', 'esc4'], [1000.0] * 4, 'esc1 given twice'),
    ([], [1000.0] * 4, '0 names'),
    (['esc1', 'esc2', 'esc3'], [1000.0] * 3, '3 names and 3 efforts'),
    (['esc1', 'esc2', 'esc3', 'esc4'], [1000.0] * 5, '5 efforts'),
])
def test_unknown_duplicate_or_missing_names_are_refused_with_the_reason(names, efforts, words):
    esc, problem = CC.by_name(names, efforts)
    assert esc is None and words in problem, problem


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf, 1e30, 65536.7, 799.9, 2200.1,
                                   0.5, -1000.0])
def test_a_value_that_is_no_pulse_is_a_problem(value):
    problem = CC.value_problem((1400.0, value, 1400.0, 1400.0), CC.PULSE_MIN_US, CC.PULSE_MAX_US)
    assert problem and problem.startswith('esc2 = '), problem


def test_pulses_within_the_range_are_fine():
    assert CC.value_problem((800.0, 1000.0, 2000.0, 2200.0), 800.0, 2200.0) is None


# ---- a fault stops every motor, latched ------------------------------------------------------
def _armed(**config):
    link, board = _link(**config)
    ok, reason = link.request_arm(board.t)
    assert ok, reason
    board.run(0.2, esc=(1400.0,) * 4)
    assert link.armed
    return link, board


def test_a_thread_fault_writes_the_stop_frame_and_disarms_latched_until_the_next_arming():
    # The node calls thread_fault when its tick or serial thread caught an exception.
    link, board = _armed()
    frame = link.thread_fault('tick thread: RuntimeError: boom', board.t + 0.001)
    _, cmd = _command(frame)
    assert not cmd.arm and cmd.esc_us == (1000,) * 4
    assert not link.armed
    assert link.disarm_reason == 'internal fault: tick thread: RuntimeError: boom'
    board.run(0.1, esc=(1400.0,) * 4)
    assert not link.armed                       # latched: good commands do not re-arm
    d = link.counters(board.t)
    assert d['internal_faults'] == '1' and d['internal_fault'].startswith('tick thread')
    assert link.request_arm(board.t)[0]
    board.run(0.1, esc=(1400.0,) * 4)
    d = link.counters(board.t)
    assert link.armed and d['internal_fault'] == 'none' and d['internal_faults'] == '1'


@pytest.mark.parametrize('bad', [math.nan, 1e30, 65536.7])
def test_armed_a_bad_value_writes_the_stop_frame_at_once_and_disarms(bad):
    # GIVEN an armed link, WHEN one effort is not a pulse, THEN the frame written now is the
    # stop pulse on all four outputs with the arm flag 0, and the bridge stays disarmed.
    link, board = _armed()
    frame = link.esc_command((1400.0, bad, 1400.0, 1400.0), board.t + 0.001)
    assert frame is not None
    _, cmd = _command(frame)
    assert not cmd.arm and cmd.esc_us == (1000,) * 4
    assert not link.armed and link.disarm_reason.startswith('/esc_command fault: esc2 = ')
    d = link.counters(board.t)
    assert d['esc_command_faults'] == '1' and d['esc_command_fault'].startswith('esc2 = ')
    # Latched: valid commands do not re-arm; arming needs the request, and is refused while the
    # newest command is bad.
    link.esc_command((1400.0, bad, 1400.0, 1400.0), board.t + 0.002)
    board.run(0.1)
    assert link.esc_command((1400.0,) * 4, board.t) is None and not link.armed
    link.esc_command((1400.0, bad, 1400.0, 1400.0), board.t + 0.001)
    ok, reason = link.request_arm(board.t + 0.001)
    assert not ok and 'last /esc_command was refused' in reason, reason
    # The fault stays in the diagnostics until the next confirmed arming.
    board.run(0.1, esc=(1000.0,) * 4)
    assert link.counters(board.t)['esc_command_fault'] != 'none'
    assert link.request_arm(board.t)[0]
    board.run(0.1, esc=(1000.0,) * 4)
    assert link.armed and link.counters(board.t)['esc_command_fault'] == 'none'
    assert link.counters(board.t)['esc_command_faults'] == '3'


def test_a_refused_message_disarms_like_a_bad_value():
    link, board = _armed()
    frame = link.command_fault('joint name(s) esc1 given twice', board.t + 0.001)
    _, cmd = _command(frame)
    assert not cmd.arm and cmd.esc_us == (1000,) * 4 and not link.armed


def test_a_valid_pulse_above_the_cap_is_capped_not_a_fault():
    link, board = _armed(esc_max_us=1500.0)
    _, cmd = _command(link.esc_command((1400.0, 1600.0, 2000.0, 1000.0), board.t + 0.001))
    assert cmd.arm and cmd.esc_us == (1400, 1500, 1500, 1000) and link.esc_faults == 0


# ---- battery in flight -----------------------------------------------------------------------
def _status(seq, vbat_mv):
    fields = dict.fromkeys(P.Status._fields, 0)
    fields.update(mode=P.MODE_FLIGHT, status=P.ST_BATTERY, req_result=P.RES_OK, ramp_ms=1000,
                  vbat_mv=vbat_mv, gyro_bias=(0.0, 0.0, 0.0), trim=(0.0, 0.0))
    return P.encode(P.Status(**fields), seq)


def test_a_low_battery_in_flight_warns_at_once_then_ramps_down_and_disarms():
    grace = 1.0
    link, board = _armed(battery_min_v=14.0, battery_land_grace_s=grace)
    link.receive(_status(200, 15000), board.t)
    link.tick(board.t)
    assert not link.take_notices() and link.counters(board.t)['battery_failsafe'] == 'ok'
    # WHEN a STATUS reads 13.5 V, THEN a warning at the next check (the tick thread's, at
    # most RESEND_S later while armed), and the countdown in diagnostics.
    t_low = board.t + 0.001
    link.receive(_status(201, 13500), t_low)
    assert link.next_deadline(t_low) <= t_low + RESEND_S
    link.tick(t_low + 0.002)
    (level, text), = link.take_notices()
    assert level == 'warning' and '13.50 V is below battery_min_v 14.00 V' in text, text
    assert link.counters(t_low)['battery_failsafe'].startswith('low: landing in 1.0')
    assert link.next_deadline(t_low + 0.5) <= t_low + grace + 1e-9
    # During the grace period the commands fly as sent (a recovered reading changes nothing).
    link.receive(_status(202, 15000), t_low + 0.1)
    sent = []
    t = t_low
    while link.armed and t < t_low + 5.0:
        t += 0.01
        frames = [link.tick(t)[0]]
        if round(t * 100) % 2 == 0:
            frames.append(link.esc_command((1400.0, 1300.0, 1600.0, 1000.0), t))
        if round(t * 100) % 2 == 1:
            board.cmd_seq = sent[-1][2] if sent else board.cmd_seq
            link.receive(_telemetry(board.seq, board.cmd_seq, FLAGS | P.FLAG_ARMED), t)
            board.seq = (board.seq + 1) & 0xFF
        for f in frames:
            for frame in P.Parser().feed(f or b''):
                if frame.type == P.TYPE_COMMAND:        # (not a REQUEST the tick sends)
                    sent.append((t, P.decode(frame), frame.seq))
    before = [c for tt, c, _ in sent if tt < t_low + grace]
    after = [(tt, c) for tt, c, _ in sent if tt >= t_low + grace]
    assert before and all(c.esc_us == (1400, 1300, 1600, 1000) for c in before)
    # THEN after the grace period the ceiling falls from 1600 us at LAND_RATE_US_S ...
    flown = [(tt, c) for tt, c in after if c.arm]
    assert flown and all(max(c.esc_us) <= 1600 - LAND_RATE_US_S * (tt - t_low - grace) + 1
                         for tt, c in flown)
    peaks = [max(c.esc_us) for _, c in flown]
    assert peaks == sorted(peaks, reverse=True) and peaks[-1] < 1100
    assert all(c.esc_us[3] == 1000 for _, c in flown)       # a lower pulse is never raised
    # ... and at esc_min_us the bridge disarms, with the reason, and sends the stop pulse.
    t_landed = t_low + grace + (1600 - 1000) / LAND_RATE_US_S
    assert not link.armed and 'landed' in link.disarm_reason
    assert abs(t - t_landed) <= 0.011
    stop = [c for tt, c in after if not c.arm]
    assert stop and stop[0].esc_us == (1000,) * 4
    assert any(level == 'error' and 'landing' in text for level, text in link.take_notices())
    link.receive(_status(203, 13500), t)
    ok, reason = link.request_arm(t)
    assert not ok and 'below battery_min_v' in reason, reason


def test_no_battery_floor_no_landing():
    link, board = _armed(battery_min_v=0.0)
    link.receive(_status(201, 9000), board.t)
    link.tick(board.t + 0.001)
    assert link.battery_low_s is None and not link.take_notices()
    assert link.counters(board.t)['battery_failsafe'] == 'off'


def test_the_grace_period_comes_from_the_config():
    link = LinkSupervisor(LinkConfig(battery_land_grace_s=7.5))
    assert link.config.battery_land_grace_s == 7.5


# ---- the virtual board's slow arming (a test double of a board, item 6) --------------------
def test_a_slow_virtual_board_arms_only_after_its_delay():
    logic = FirmwareLogic(0.0)
    logic.arm_delay_s = 0.3
    logic.command(P.Command((1000,) * 4, False), 1, 0.0)
    edges = [0.01 * k for k in range(1, 100)]      # the bridge repeats the edge every 10 ms
    for t in edges:
        logic.command(P.Command((1000,) * 4, True), 2, t)
        if logic.armed:
            break
    assert logic.armed and t - edges[0] == pytest.approx(0.3, abs=0.011)
