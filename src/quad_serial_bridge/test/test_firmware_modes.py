"""
The firmware's new rules in the Python mirror (firmware_logic.py), as the simavr tests show.

Spin-up ramp, latched kill, ESC calibration (sequence, refusals, boot window, comms watchdog),
requests and STATUS, IMU calibration with the stillness check and its EEPROM record. The same
cases run on the compiled firmware in test_simavr_safety.py; the boot window (60 s) is only
checked here, where it costs no simulated minute.
"""
import math

import pytest

from quad_serial_bridge import calibration as C
from quad_serial_bridge import protocol as P
from quad_serial_bridge.firmware_logic import COMMS_TIMEOUT_S, FirmwareLogic

STOP = (1000,) * 4


def _cmd(esc, arm):
    return P.Command(tuple(esc), arm)


def _keepalive(fw, t0, t1, seq=0):
    """Send the PC's stop commands every 20 ms, each acknowledging a telemetry frame."""
    t = t0
    while t < t1 - 1e-9:
        tel = round(t / 0.02) & 0xFF
        fw.telemetry_sent(tel, t - 0.005)
        fw.command(P.Command(STOP, False, tel), seq, t)
        fw.update(t)
        t += 0.02
    return t


def _fly(fw, esc, t0, t1, seq=10):
    """Send esc_us with the arm flag every 20 ms in [t0, t1]; return the last time."""
    t = t0
    while t <= t1 + 1e-9:
        fw.command(_cmd(esc, True), seq, t)
        t += 0.02
    return t - 0.02


def _arm(fw, t):
    fw.command(_cmd(STOP, False), 1, t)
    fw.command(_cmd(STOP, True), 2, t + 0.02)
    assert fw.armed
    return t + 0.02


def test_the_pins_ramp_up_from_stop_after_each_arming_edge():
    fw = FirmwareLogic(0.0)
    t = _arm(fw, 0.1)
    want = (1500, 1500, 1800, 1200)
    fw.command(_cmd(want, True), 3, t + 0.01)
    assert fw.esc_us == want                               # commanded ...
    assert fw.applied(t + 0.02) == (1020,) * 4             # ... but 20 ms into a 1 s ramp
    _fly(fw, want, t + 0.02, t + 0.3)
    assert fw.applied(t + 0.3) == (1300, 1300, 1300, 1200)
    _fly(fw, want, t + 0.3, t + 0.9)
    assert fw.applied(t + 0.9) == want
    assert fw.status(t + 0.5).status & P.ST_RAMPING and not fw.status(t + 1.1).status & \
        P.ST_RAMPING


def test_the_ramp_time_has_a_floor_and_cannot_change_while_armed():
    fw = FirmwareLogic(0.0)
    assert fw.request(P.Request(P.REQ_RAMP_MS, value=100, req_id=1), 0.1) == 7
    assert fw.request(P.Request(P.REQ_RAMP_MS, value=500, req_id=2), 0.1) == P.RES_OK
    _arm(fw, 0.2)
    assert fw.request(P.Request(P.REQ_RAMP_MS, value=250, req_id=3), 0.3) == 2
    assert fw.ramp_ms == 500


def test_kill_stops_and_latches_until_boot():
    fw = FirmwareLogic(0.0)
    t = _fly(fw, (1400,) * 4, _arm(fw, 0.1), 1.3)
    assert fw.applied(t) == (1400,) * 4
    t -= 1.2
    fw.kill(t + 1.21)
    assert not fw.armed and fw.applied(t + 1.22) == STOP and fw.flags() & P.FLAG_KILLED
    fw.command(_cmd(STOP, False), 4, t + 1.3)
    fw.command(_cmd(STOP, True), 5, t + 1.32)           # a fresh edge: still refused
    assert not fw.armed and fw.status(t + 1.33).status & P.ST_KILLED
    fresh = FirmwareLogic(0.0)                           # killed before ever arming
    fresh.command(_cmd(STOP, False), 1, 0.1)
    fresh.kill(0.11)
    assert fresh.request(P.Request(P.REQ_ESC_CAL_START, P.PROPS_OFF, req_id=2), 0.12) == 9


def test_esc_calibration_sequence_max_then_min_then_disarmed():
    fw = FirmwareLogic(0.0)
    _keepalive(fw, 0.1, 0.5)
    assert fw.request(P.Request(P.REQ_ESC_CAL_START, P.PROPS_OFF, req_id=7), 0.5) == P.RES_BUSY
    assert fw.applied(0.51) == (2000,) * 4 and fw.flags() & P.FLAG_ESC_CAL
    t = _keepalive(fw, 0.5, 2.0)                         # commands keep it alive, never arm
    fw.command(_cmd(STOP, True), 9, t)
    assert not fw.armed and fw.applied(t) == (2000,) * 4
    assert fw.request(P.Request(P.REQ_ESC_CAL_LOW, req_id=8), t) == P.RES_BUSY
    assert fw.applied(t + 0.01) == STOP and fw.status(t).mode == P.MODE_ESC_CAL_LOW
    t2 = _keepalive(fw, t, t + 4.1)
    assert fw.status(t2).mode == P.MODE_FLIGHT and fw.req == (8, P.REQ_ESC_CAL_LOW, P.RES_OK)


@pytest.mark.parametrize('case, result', [
    ('no token', 4), ('no link', 10), ('armed before', 2), ('window closed', 3),
    ('busy', 8)])
def test_esc_calibration_refusals(case, result):
    fw = FirmwareLogic(0.0)
    t = 0.1 if case != 'window closed' else 60.5
    if case != 'no link':
        t = _keepalive(fw, t, t + 0.2)
    if case == 'armed before':
        t = _arm(fw, t)
        fw.command(_cmd(STOP, False), 3, t + 0.02)
        t += 0.02
    if case == 'busy':
        fw.request(P.Request(P.REQ_GYRO_CAL, req_id=1), t)
    arg = 0x5A if case == 'no token' else P.PROPS_OFF
    assert fw.request(P.Request(P.REQ_ESC_CAL_START, arg, req_id=2), t) == result
    assert fw.applied(t) == STOP


def test_the_comms_watchdog_ends_the_esc_calibration():
    fw = FirmwareLogic(0.0)
    t = _keepalive(fw, 0.1, 0.5)
    fw.request(P.Request(P.REQ_ESC_CAL_START, P.PROPS_OFF, req_id=1), t)
    assert fw.applied(t + COMMS_TIMEOUT_S - 0.03) == (2000,) * 4
    assert fw.applied(t + COMMS_TIMEOUT_S + 0.01) == STOP     # the interrupt's half
    fw.check(t + COMMS_TIMEOUT_S + 0.01)                      # the loop's half
    assert fw.mode == P.MODE_FLIGHT and fw.req[2] == 12


def test_gyro_calibration_refuses_a_moving_stand_and_stores_a_still_one():
    fw = FirmwareLogic(0.0)
    fw.request(P.Request(P.REQ_GYRO_CAL, req_id=1), 0.0)
    for k in range(51):
        wobble = 0.2 * math.sin(2 * math.pi * k / 50)       # rad/s: a stand swinging at 1 Hz
        if fw.imu_sample((0.0, 0.0, 0.0), (0.01 + wobble, -0.02, 0.005), k * 0.02):
            break
    assert fw.req == (1, P.REQ_GYRO_CAL, 5) and not fw.cal_stored
    fw.request(P.Request(P.REQ_GYRO_CAL, req_id=2), 2.0)
    for k in range(51):
        if fw.imu_sample((0.1, -0.05, 0.0), (0.01, -0.02, 0.005), 2.0 + k * 0.02):
            break
    assert fw.req == (2, P.REQ_GYRO_CAL, P.RES_OK) and fw.cal_stored
    fw.request(P.Request(P.REQ_GYRO_CAL, req_id=3), 4.0)   # white noise as the plant sensor
    rng = __import__('random').Random(1)
    for k in range(51):
        noisy = tuple(v + rng.gauss(0.0, 0.02) for v in (0.01, -0.02, 0.005))
        if fw.imu_sample((0.1, -0.05, 0.0), noisy, 4.0 + k * 0.02):
            break
    assert fw.req == (3, P.REQ_GYRO_CAL, P.RES_OK)
    fw.gyro_bias = (0.01, -0.02, 0.005)
    att, rates = fw.correct((0.1, -0.05, 0.3), (0.01, -0.02, 0.005))
    assert rates == pytest.approx((0.0, 0.0, 0.0)) and att == (0.1, -0.05, 0.3)
    status, rec = C.unpack(fw.record())
    assert status == C.OK and rec['valid'] == C.VALID_GYRO
    again = FirmwareLogic(5.0, record=fw.record())           # next boot loads it
    assert again.cal_stored and again.flags() & P.FLAG_IMU_CAL
    assert again.gyro_bias == pytest.approx((0.01, -0.02, 0.005), abs=C.GYRO_RAD_S_PER_LSB)
    bad = bytearray(fw.record())
    bad[5] ^= 1
    broken = FirmwareLogic(5.0, record=bytes(bad))
    assert broken.cal_corrupt and not broken.cal_stored and broken.gyro_bias == (0.0,) * 3


def test_the_esc_calibration_ends_when_the_pc_acknowledges_no_telemetry():
    # Issue 23 item 4, as the simavr test: keepalives keep coming, their ack frozen at 1.0 s.
    fw = FirmwareLogic(0.0)
    t = _keepalive(fw, 0.1, 0.5)
    assert fw.request(P.Request(P.REQ_ESC_CAL_START, P.PROPS_OFF, req_id=3), t) == P.RES_BUSY
    t = _keepalive(fw, t, 1.0)
    seen = fw.last_ack_s
    while t < 1.3:
        fw.telemetry_sent(round(t / 0.02) & 0xFF, t - 0.005)
        fw.command(P.Command(STOP, False, round(0.98 / 0.02) & 0xFF), 0, t)
        fw.update(t)
        if t - seen <= 0.1:
            assert fw.mode == P.MODE_ESC_CAL_HIGH, t
        t += 0.01
    assert fw.mode == P.MODE_FLIGHT and fw.req == (3, P.REQ_ESC_CAL_START, P.RES_NO_TELEMETRY)
    assert fw.applied(t) == STOP


def test_a_repeated_request_id_is_answered_again_not_run_again():
    fw = FirmwareLogic(0.0)
    t = _keepalive(fw, 0.1, 0.5)
    start = P.Request(P.REQ_ESC_CAL_START, P.PROPS_OFF, req_id=40)
    assert fw.request(start, t) == P.RES_BUSY
    assert fw.request(start, t + 0.01) == P.RES_BUSY          # the same id: same answer
    assert fw.request(start._replace(req_id=41), t + 0.02) == 8   # a new one runs: busy
    assert fw.status(t).req_id == 41
