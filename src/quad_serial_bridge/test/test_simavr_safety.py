"""
Before propellers spin, on the compiled firmware in simavr (issue 16).

The real quad_stand.elf on simavr's ATmega328P (harness firmware/simavr_stand/simavr_stand.c):
the spin-up ramp and the kill input decided in the Timer1 interrupt, the ESC throttle-range
calibration (its pulse sequence on the pins, its refusals, the comms watchdog inside it), no
path to the maximum pulse while disarmed, the gyro and level calibration with the stillness
check, stored in EEPROM with version and CRC and loaded at the next boot, the mounting
orientation, and the battery sense. Widths are measured on the pins D4..D7; flags and results
come from the TELEMETRY and STATUS frames the firmware writes. All times are simulated.
"""
import random

import pytest

from quad_serial_bridge import calibration as C
from quad_serial_bridge import protocol as P
from quad_serial_bridge import simavr_stand as S

STOP_US, MAX_US = 1000.0, 2000.0
TOL_US = 12.0              # the falling edge waits behind the other ISRs (Timer0, UART, TWI)
PERIOD_S = 0.0025
LEVEL = (0.0, 0.0)
STOP = (1000,) * 4


@pytest.fixture(scope='module')
def board(tmp_path_factory):
    """Build the firmware and the harness once; return a runner of scenarios."""
    elf = S.build_firmware(tmp_path_factory.mktemp('fw'))
    harness = S.build_harness(tmp_path_factory.mktemp('simavr'))

    def run(duration_s, schedule=(), **kw):
        schedule = sorted(schedule, key=lambda x: x[0])
        sim = S.run_firmware(harness, elf, duration_s, schedule, **kw)
        assert sim.end_s == pytest.approx(duration_s, abs=1e-3), 'the simulation stopped early'
        assert sim.crc_errors == 0
        sim.arrival = {}                 # scheduled time -> when its last byte reached the UART
        for (t, _), t_in in zip(schedule, sim.delivered):
            sim.arrival.setdefault(t, t_in)
        return sim
    return run


def _request(t_s, code, arg=0, value=0, seq=0):
    """Return the schedule line of one REQUEST; `seq` is its frame SEQ and its request id."""
    return [(t_s, P.encode(P.Request(code, arg, value, seq), seq))]


def _keepalive(t0, t1, seq0=0):
    return S.command_schedule(t0, t1, STOP, False, seq0)


def _armed_at(t_arm, t_end, esc_us, seq0=0):
    """Stop with arm 0 from 0.3 s, the arm edge (stop pulse) at t_arm, then esc_us, armed."""
    return (S.command_schedule(0.3, t_arm, STOP, False, seq0)
            + S.command_schedule(t_arm, t_arm + 0.01, STOP, True, seq0 + 100)
            + S.command_schedule(t_arm + 0.02, t_end, esc_us, True, seq0 + 101))


def _result(sim, code, seq, final=True):
    """Return the STATUS frames answering REQUEST (code, seq); the last one when final."""
    got = [m for _, m in sim.messages(P.Status) if m.req_id == seq and m.req_code == code]
    assert got, f'no STATUS answered request {code} (seq {seq})'
    return got[-1] if final else got


def _widths(sim, t0=0.0, t1=float('inf')):
    return [w for pin in range(4) for w in sim.pulse_widths(pin, t0, t1)]


# ---- spin-up ramp --------------------------------------------------------------------------
def test_arming_ramps_the_pulses_up_from_stop_over_the_ramp_time(board):
    # GIVEN the default ramp (1 s from the stop to the maximum pulse), WHEN the board arms and
    # is commanded 1500 us at once, THEN the pins follow the ramp, not a step.
    want = (1500, 1500, 1800, 1200)
    sim = board(1.6, _armed_at(0.5, 1.6, want), mpu_tilt_rad=LEVEL)
    t_edge = sim.arrival[0.5]
    for pin, target in enumerate(want):
        pulses = [(t, w) for t, w in sim.pulses[pin] if t > t_edge]
        for t, w in pulses:
            ceiling = STOP_US + (MAX_US - STOP_US) * (t - t_edge) / 1.0
            assert w <= min(target, ceiling) + TOL_US, (t - t_edge, w)
        # ... up to the target, reached after (target - 1000) / 1000 s of ramp.
        reach = (target - STOP_US) / 1000.0
        late = [w for t, w in pulses if t > t_edge + reach + 2 * PERIOD_S]
        assert late and all(abs(w - target) <= TOL_US for w in late)
        early = [w for t, w in pulses if t < t_edge + 0.05]
        assert max(early) < STOP_US + 60                 # no step: ~1050 us after 50 ms
        if pin == 0:
            t_1500 = min(t for t, w in pulses if w >= 1500 - TOL_US) - t_edge
            print(f'simavr spin-up ramp: 1500 us reached {t_1500 * 1e3:.0f} ms after the '
                  f'arming edge (the old firmware: within one 2.5 ms period)')
    # Telemetry reports what the pins carry (the ramped pulses), and STATUS says RAMPING.
    tel = sim.messages(P.Telemetry, t_edge + 0.1, t_edge + 0.2)
    assert tel and all(m.armed and 1090 <= m.esc_us[0] <= 1210 for _, m in tel)
    ramping = sim.messages(P.Status, t_edge + 0.05, t_edge + 0.6)
    assert ramping and all(m.status & P.ST_RAMPING for _, m in ramping)
    assert not any(m.status & P.ST_RAMPING for _, m in sim.messages(P.Status, t_edge + 1.05))


def test_the_ramp_time_is_settable_but_never_below_its_floor_nor_while_armed(board):
    sched = (_request(0.35, P.REQ_RAMP_MS, value=100, seq=1)       # below 250 ms: refused
             + _request(0.40, P.REQ_RAMP_MS, value=500, seq=2)
             + _request(0.80, P.REQ_RAMP_MS, value=250, seq=3)     # armed: refused
             + _armed_at(0.5, 1.2, (2000,) * 4))
    sim = board(1.2, sched, mpu_tilt_rad=LEVEL)
    assert _result(sim, P.REQ_RAMP_MS, 1).req_result == 7        # RES_BAD_ARG
    assert _result(sim, P.REQ_RAMP_MS, 2).req_result == P.RES_OK
    assert _result(sim, P.REQ_RAMP_MS, 3).req_result == 2        # RES_ARMED
    assert _result(sim, P.REQ_RAMP_MS, 3).ramp_ms == 500
    t_edge = sim.arrival[0.5]
    ramp = [(t - t_edge, w) for t, w in sim.pulses[0] if t_edge < t < t_edge + 0.45]
    assert len(ramp) > 150 and all(w <= STOP_US + 2000.0 * dt + TOL_US for dt, w in ramp)
    assert all(abs(w - (STOP_US + 2000.0 * dt)) <= 2 * TOL_US     # 500 ms from stop to max
               for dt, w in ramp if dt > 0.03)                   # (2000 us from 20 ms on)
    assert max(sim.pulse_widths(0, t_edge, 1.2)) == pytest.approx(MAX_US, abs=TOL_US)


# ---- hardware kill --------------------------------------------------------------------------
def test_kill_input_stops_every_pin_within_two_periods_and_latches(board):
    # Armed and flying; D2 is pulled to ground at 1.0 s; commands and new arming edges keep
    # coming, but the pins stay at the stop pulse and the telemetry reports KILLED, disarmed.
    fly = _armed_at(0.5, 1.3, (1400,) * 4)
    rearm = (S.command_schedule(1.3, 1.4, STOP, False, 200)
             + S.command_schedule(1.4, 1.8, STOP, True, 220))
    sim = board(1.8, fly + rearm, mpu_tilt_rad=LEVEL, kill_s=1.0)
    assert all(abs(w - 1400) <= TOL_US for w in _widths(sim, 0.9, 1.0))
    for pin in range(4):
        after = [(t, w) for t, w in sim.pulses[pin] if t > 1.0]
        assert after[0][0] - 1.0 <= 2 * PERIOD_S + 1e-4 or abs(after[0][1] - 1400) <= TOL_US
        assert all(abs(w - STOP_US) <= TOL_US for t, w in after if t > 1.0 + 2 * PERIOD_S)
    tel = sim.messages(P.Telemetry, 1.03, 1.8)
    assert tel and all(m.flags & P.FLAG_KILLED and not m.armed for _, m in tel)
    assert all(m.status & P.ST_KILLED for _, m in sim.messages(P.Status, 1.03))


def test_kill_input_acts_in_the_interrupt_while_the_loop_is_hung(board):
    # The I2C bus hangs at 1.0 s (the loop stops; the comms watchdog would stop the pins only
    # ~100 ms after the last command): a kill at 1.02 s stops them within two periods.
    sim = board(1.2, _armed_at(0.5, 1.2, (1400,) * 4), mpu_tilt_rad=LEVEL,
                i2c_stuck_s=(1.0, 2.0), kill_s=1.02)
    last_high = 0.0
    for pin in range(4):
        highs = [t for t, w in sim.pulses[pin] if t > 1.0 and w > STOP_US + 50]
        assert highs and max(highs) <= 1.02 + 2 * PERIOD_S, max(highs)
        assert all(abs(w - STOP_US) <= TOL_US for w in sim.pulse_widths(pin, 1.03, 1.1))
        last_high = max(last_high, max(highs))
    first_stop = min(t for pin in range(4) for t, w in sim.pulses[pin]
                     if t > last_high and abs(w - STOP_US) <= TOL_US)
    print(f'simavr kill with the loop hung: stop pulses from {(first_stop - 1.02) * 1e3:.2f} ms '
          f'after the kill (two 2.5 ms samples latch it)')
    assert sim.resets == [] or min(sim.resets) > 1.1


def test_without_kill_the_same_hang_keeps_the_pulses_until_the_comms_watchdog(board):
    # The check above is not vacuous: without the kill the pins still fly after 1.03 s.
    sim = board(1.1, _armed_at(0.5, 1.1, (1400,) * 4), mpu_tilt_rad=LEVEL,
                i2c_stuck_s=(1.0, 2.0))
    assert any(abs(w - 1400) <= TOL_US for w in _widths(sim, 1.03, 1.06))


# ---- ESC throttle-range calibration ---------------------------------------------------------
def test_esc_calibration_outputs_max_until_confirmed_then_min_then_disarmed(board):
    sched = (_keepalive(0.3, 6.5) + _request(0.6, P.REQ_ESC_CAL_START, P.PROPS_OFF, seq=1)
             + _request(2.0, P.REQ_ESC_CAL_LOW, seq=2))
    sim = board(6.5, sched)
    start = _result(sim, P.REQ_ESC_CAL_START, 1, final=False)[0]
    assert start.req_result == P.RES_BUSY and start.mode == P.MODE_ESC_CAL_HIGH
    t_start, t_low = sim.arrival[0.6], sim.arrival[2.0]
    # Stop before, max from the next period on, min (= stop) after the confirmation.
    assert all(abs(w - STOP_US) <= TOL_US for w in _widths(sim, 0.0, t_start))
    high = _widths(sim, t_start + PERIOD_S, t_low - 1e-4)
    assert len(high) > 4 * 500 and all(abs(w - MAX_US) <= TOL_US for w in high)
    assert all(abs(w - STOP_US) <= TOL_US for w in _widths(sim, t_low + PERIOD_S, 6.5))
    flags = sim.messages(P.Telemetry, t_start + 0.02, t_low)
    assert flags and all(m.flags & P.FLAG_ESC_CAL and m.esc_us == (2000,) * 4
                         and not m.armed for _, m in flags)
    # The minimum pulse is held 4 s, then the board is back to disarmed flight mode: done.
    modes = [(t, m.mode) for t, m in sim.messages(P.Status)]
    assert any(mode == P.MODE_ESC_CAL_LOW for t, mode in modes if t_low < t < t_low + 3.9)
    back = [t for t, mode in modes if t > t_low and mode == P.MODE_FLIGHT]
    assert back and 4.0 <= back[0] - t_low <= 4.3
    assert _result(sim, P.REQ_ESC_CAL_LOW, 2).req_result == P.RES_OK
    assert not any(m.flags & P.FLAG_ESC_CAL for _, m in sim.messages(P.Telemetry, back[0]))


def test_esc_calibration_is_refused_without_the_token_without_link_and_after_arming(board):
    no_token = board(1.0, _keepalive(0.3, 1.0) + _request(0.6, P.REQ_ESC_CAL_START, 0, seq=1))
    no_link = board(1.0, _request(0.6, P.REQ_ESC_CAL_START, P.PROPS_OFF, seq=1))
    armed_once = board(1.6, _armed_at(0.4, 0.6, STOP) + _keepalive(0.6, 1.6, 150)
                       + _request(1.0, P.REQ_ESC_CAL_START, P.PROPS_OFF, seq=1),
                       mpu_tilt_rad=LEVEL)
    for sim, code in ((no_token, 4), (no_link, 10), (armed_once, 2)):
        assert _result(sim, P.REQ_ESC_CAL_START, 1).req_result == code
        assert max(_widths(sim)) < STOP_US + TOL_US
    assert any(m.armed for _, m in armed_once.messages(P.Telemetry))


def test_the_comms_watchdog_ends_an_esc_calibration(board):
    # Max pulse, then the PC goes silent at 1.5 s: stop pulse within 100 ms, mode back to
    # flight with the result "timed out".
    sim = board(2.0, _keepalive(0.3, 1.5) + _request(0.6, P.REQ_ESC_CAL_START, P.PROPS_OFF,
                                                     seq=1))
    t_last = sim.delivered[-1] if sim.delivered[-1] < 1.6 else max(
        t for t in sim.delivered if t < 1.6)
    assert any(abs(w - MAX_US) <= TOL_US for w in _widths(sim, 1.3, 1.5))
    for pin in range(4):
        high = [t for t, w in sim.pulses[pin] if w > STOP_US + 50]
        assert max(high) <= t_last + 0.100
    final = _result(sim, P.REQ_ESC_CAL_START, 1)
    # (the silent PC acknowledges no telemetry either: that rule may end it first, result 13)
    assert final.mode == P.MODE_FLIGHT and final.req_result in (12, P.RES_NO_TELEMETRY)


def test_esc_calibration_ends_when_the_pc_stops_acknowledging_telemetry(board):
    # Issue 23 item 4: the PC's keepalives still arrive, but from 1.5 s their telemetry ack
    # stays at the last frame it saw (the PC lost the board's telemetry). The maximum pulse
    # ends within 100 ms of that frame, result 13; the comms watchdog alone would never end it.
    sim = board(2.2, _keepalive(0.3, 2.2) + _request(0.6, P.REQ_ESC_CAL_START, P.PROPS_OFF,
                                                     seq=1), ack_until_s=1.5)
    t_seen = max(t for t, _ in sim.messages(P.Telemetry, 0.0, 1.5 - 1e-3))
    assert any(abs(w - MAX_US) <= TOL_US for w in _widths(sim, 1.5, t_seen + 0.09))
    for pin in range(4):
        high = [t for t, w in sim.pulses[pin] if w > STOP_US + 50]
        assert max(high) <= t_seen + 0.100 + PERIOD_S, (pin, max(high) - t_seen)
    final = _result(sim, P.REQ_ESC_CAL_START, 1)
    assert final.mode == P.MODE_FLIGHT and final.req_result == P.RES_NO_TELEMETRY
    last_high = max(t for pin in range(4) for t, w in sim.pulses[pin] if w > STOP_US + 50)
    print(f'simavr ESC calibration: maximum pulse ended {(last_high - t_seen) * 1e3:.1f} ms '
          'after the last telemetry frame the PC acknowledged')


def test_a_repeated_request_id_is_answered_again_not_run_again(board):
    # Issue 23 item 5: the bridge resends a request whose answer it did not get, with the same
    # id: the board answers it again (BUSY, as the first time) instead of running it again
    # (which would be "not in this mode"); a new id is run.
    sched = (_keepalive(0.3, 1.6) + _request(0.6, P.REQ_ESC_CAL_START, P.PROPS_OFF, seq=5)
             + _request(0.8, P.REQ_ESC_CAL_START, P.PROPS_OFF, seq=5)
             + _request(1.0, P.REQ_ESC_CAL_START, P.PROPS_OFF, seq=7)
             + _request(1.2, P.REQ_ESC_CAL_ABORT, seq=8))
    sim = board(1.6, sched)
    again = [m for t, m in sim.messages(P.Status, sim.arrival[0.8], sim.arrival[1.0])
             if m.req_id == 5]
    assert again and all(m.req_result == P.RES_BUSY for m in again)
    assert _result(sim, P.REQ_ESC_CAL_START, 7).req_result == 8       # RES_WRONG_MODE
    assert _result(sim, P.REQ_ESC_CAL_ABORT, 8).req_result == P.RES_OK
    assert all(abs(w - MAX_US) <= TOL_US for w in _widths(sim, 0.7, 1.19))
    assert all(abs(w - STOP_US) <= TOL_US for w in _widths(sim, sim.arrival[1.2] + PERIOD_S))


def test_no_other_path_reaches_the_max_pulse_while_disarmed(board):
    # Random traffic from a confused PC: commands at up to 2000 us with any arm flag, but every
    # 1 -> arm attempt above 1100 us (refused), REQUESTs of every other code with random
    # arguments, garbage. The pins never carry more than the stop pulse.
    rng = random.Random(16)
    sched = []
    for k in range(150):
        t = 0.3 + 0.02 * k
        kind = rng.random()
        if kind < 0.5:
            arm = rng.random() < 0.5
            esc = tuple(rng.randint(1101 if arm else 900, 2100) for _ in range(4))
            sched.append((t, P.encode(P.Command(esc, arm), k & 0xFF)))
        elif kind < 0.8:
            code = rng.choice([0, 2, 3, 4, 5, 6, 7, 8, 9, 10, 200])
            sched += _request(t, code, rng.randint(0, 255), rng.randint(0, 65535), 2 * k + 1)
        else:
            sched.append((t, bytes(rng.getrandbits(8) for _ in range(20))))
        if rng.random() < 0.3:     # an ESC calibration start without the token
            sched += _request(t + 0.005, P.REQ_ESC_CAL_START, rng.randint(0, 0xA4), 0,
                              2 * k + 2)
    sim = board(3.4, sched, mpu_tilt_rad=LEVEL)
    widths = _widths(sim)
    assert len(widths) > 4 * 1300 and max(widths) < STOP_US + TOL_US
    assert not any(m.armed or m.flags & P.FLAG_ESC_CAL for _, m in sim.messages(P.Telemetry))


# ---- IMU calibration --------------------------------------------------------------------------
def test_gyro_and_level_calibration_are_stored_with_crc_and_loaded_at_boot(board, tmp_path):
    ee1, ee2 = tmp_path / 'ee1.bin', tmp_path / 'ee2.bin'
    tilt = (0.10, -0.05)
    sched = (_keepalive(0.3, 3.0) + _request(0.6, P.REQ_GYRO_CAL, seq=1)
             + _request(1.8, P.REQ_LEVEL_CAL, seq=2))
    sim = board(3.0, sched, mpu_tilt_rad=tilt, eeprom_out=ee1)
    boot = sim.messages(P.Status)[0][1]
    assert not boot.status & (P.ST_CAL_STORED | P.ST_GYRO_CAL | P.ST_LEVEL_CAL)
    before = sim.messages(P.Telemetry, 0.5, 0.6)
    assert all(m.roll == pytest.approx(0.10, abs=2e-3) for _, m in before)
    busy = _result(sim, P.REQ_GYRO_CAL, 1, final=False)
    assert busy[0].req_result == P.RES_BUSY and busy[0].mode == P.MODE_IMU_CAL
    gyro = _result(sim, P.REQ_GYRO_CAL, 1)
    level = _result(sim, P.REQ_LEVEL_CAL, 2)
    assert gyro.req_result == P.RES_OK and level.req_result == P.RES_OK
    # The harness's gyro bias is (30, -20, 12) LSB; the trim is the tilt it was given.
    rad = C.GYRO_RAD_S_PER_LSB
    assert level.gyro_bias == pytest.approx((30 * rad, -20 * rad, 12 * rad), abs=2e-4)
    assert level.trim == pytest.approx(tilt, abs=2e-4)
    assert level.status & (P.ST_CAL_STORED | P.ST_GYRO_CAL | P.ST_LEVEL_CAL) == (
        P.ST_CAL_STORED | P.ST_GYRO_CAL | P.ST_LEVEL_CAL)
    after = sim.messages(P.Telemetry, 2.9)
    assert after and all(abs(m.roll) < 2e-3 and abs(m.pitch) < 2e-3
                         and m.flags & P.FLAG_IMU_CAL for _, m in after)
    status, record = C.unpack(ee1.read_bytes())
    assert status == C.OK and record['gyro_bias'] == (30, -20, 12)
    assert record['valid'] == C.VALID_GYRO | C.VALID_LEVEL
    assert record['trim'] == pytest.approx((tilt[0] * 1e4, tilt[1] * 1e4), abs=2)

    # Next power-up: loaded at boot (flags from the first frames), level from the start.
    again = board(1.0, mpu_tilt_rad=tilt, eeprom_in=ee1)
    first = again.messages(P.Status)[0][1]
    assert first.status & P.ST_CAL_STORED and first.status & P.ST_LEVEL_CAL
    tel = again.messages(P.Telemetry, 0.5)
    assert tel and all(abs(m.roll) < 2e-3 and m.flags & P.FLAG_IMU_CAL for _, m in tel)

    # One flipped bit: the CRC rejects the record, the board says so and uses no trim.
    bad = bytearray(ee1.read_bytes())
    bad[10] ^= 0x04
    ee2.write_bytes(bytes(bad))
    corrupt = board(1.0, mpu_tilt_rad=tilt, eeprom_in=ee2)
    first = corrupt.messages(P.Status)[0][1]
    assert first.status & P.ST_CAL_CORRUPT and not first.status & P.ST_CAL_STORED
    tel = corrupt.messages(P.Telemetry, 0.5)
    assert all(m.roll == pytest.approx(0.10, abs=2e-3) and not m.flags & P.FLAG_IMU_CAL
               for _, m in tel)


def test_calibration_is_refused_while_the_stand_moves(board, tmp_path):
    # A stored gyro calibration lets the IMU start on a moving stand; a new calibration
    # then sees the gyro wobble (+-300 LSB) and refuses, keeping the stored values.
    ee = tmp_path / 'ee.bin'
    ee.write_bytes(C.pack(0, C.VALID_GYRO, (30, -20, 12), (0, 0)) + b'\xff' * 1008)
    sim = board(2.0, _keepalive(0.3, 2.0) + _request(0.6, P.REQ_GYRO_CAL, seq=1)
                + _request(1.8, P.REQ_LEVEL_CAL, seq=2), mpu_tilt_rad=LEVEL,
                mpu_wobble_lsb=300, eeprom_in=ee, eeprom_out=ee)
    assert _result(sim, P.REQ_GYRO_CAL, 1).req_result == 5       # RES_MOVING
    assert C.unpack(ee.read_bytes())[1]['gyro_bias'] == (30, -20, 12)
    # Without a stored bias the boot refuses the IMU on a moving stand (IMU_OK stays off).
    moving = board(1.5, mpu_tilt_rad=LEVEL, mpu_wobble_lsb=300)
    assert not any(m.imu_ok for _, m in moving.messages(P.Telemetry))
    still = board(1.0, mpu_tilt_rad=LEVEL, mpu_wobble_lsb=20)     # sensor noise: accepted
    assert all(m.imu_ok for _, m in still.messages(P.Telemetry, 0.5))


@pytest.mark.parametrize('orientation', [1, 2, 3])
def test_mounting_orientation_rotates_the_sensor_axes(board, orientation):
    tilt = (0.12, -0.07)
    sim = board(3.0, _keepalive(0.3, 3.0)      # 2.4 s after the change: the filter settled
                + _request(0.6, P.REQ_ORIENTATION, orientation, seq=1), mpu_tilt_rad=tilt)
    assert _result(sim, P.REQ_ORIENTATION, 1).orientation == orientation
    # The sensor reads gravity at `tilt` in its own axes; the body axes are rotated from it.
    import math
    g = 8192.0
    sensor = (round(-math.sin(tilt[1]) * g), round(math.sin(tilt[0]) * math.cos(tilt[1]) * g),
              round(math.cos(tilt[0]) * math.cos(tilt[1]) * g))
    want = C.tilt(C.orient(orientation, sensor))
    _, m = sim.messages(P.Telemetry)[-1]
    assert (m.roll, m.pitch) == pytest.approx(want, abs=4e-3)
    assert (m.roll, m.pitch) != pytest.approx(tilt, abs=2e-2)


# ---- battery ------------------------------------------------------------------------------
def test_battery_sense_reports_the_voltage_and_refuses_arming_below_the_floor(board):
    # 3.8 V on A0 through the 10k/3.3k divider is 15.3 V of battery.
    ok = board(1.2, _request(0.35, P.REQ_BATTERY, value=14000, seq=1)
               + _armed_at(0.6, 1.2, STOP), mpu_tilt_rad=LEVEL, vbat_mv=3800)
    low = board(1.2, _request(0.35, P.REQ_BATTERY, value=16000, seq=1)
                + _armed_at(0.6, 1.2, STOP), mpu_tilt_rad=LEVEL, vbat_mv=3800)
    for sim in (ok, low):
        st = sim.messages(P.Status, 0.6)
        assert st and all(m.status & P.ST_BATTERY for _, m in st)
        assert st[-1][1].vbat_mv == pytest.approx(3800 * 13.3 / 3.3, rel=0.01)
    # The floor the board applies is in its STATUS (issue 23 item 8: the bridge confirms it).
    assert ok.messages(P.Status, 0.6)[-1][1].vbat_min_mv == 14000
    assert low.messages(P.Status, 0.6)[-1][1].vbat_min_mv == 16000
    assert any(m.armed for _, m in ok.messages(P.Telemetry, 0.7))
    assert not any(m.armed for _, m in low.messages(P.Telemetry))
