"""
The compiled Uno firmware, run in simavr: frames, ESC pulses, comms and hardware watchdogs.

Issue 6: "run the compiled firmware in simavr to check the watchdog and the frames". The real
quad_stand.elf (arduino-mk build) runs on simavr's ATmega328P at 16 MHz through the harness
firmware/simavr_stand/simavr_stand.c. Every time below is simulated time. The ESC pulse
widths are measured on the pins D4..D7 (edge to edge), not taken from the telemetry; the
flags come from the telemetry frames the firmware writes to its UART. The IMU is a simulated
MPU6050 on the I2C bus, or none.
"""
import math

import pytest

from quad_serial_bridge import protocol as P
from quad_serial_bridge import simavr_stand as S

STOP_US = 1000.0
WIDTH_TOL_US = 13.0        # an edge waits behind the other ISRs (Timer0, UART, TWI): 12.1 us seen
ESC_PERIOD_S = 0.0025
COMMS_TIMEOUT_S = 0.100
FLY_US = (1200, 1300, 1400, 1500)
LEVEL = (0.0, 0.0)
RAMP_S = 0.25              # the shortest spin-up ramp, set by _arm_then_fly (the default is 1 s)


@pytest.fixture(scope='module')
def board(tmp_path_factory):
    """Build the firmware and the harness once; return a runner of scenarios."""
    elf = S.build_firmware(tmp_path_factory.mktemp('fw'))
    harness = S.build_harness(tmp_path_factory.mktemp('simavr'))

    def run(duration_s, schedule=(), **kw):
        sim = S.run_firmware(harness, elf, duration_s, schedule, **kw)
        assert sim.end_s == pytest.approx(duration_s, abs=1e-3), 'the simulation stopped early'
        assert sim.crc_errors == 0
        return sim
    return run


def _request(t_s, code, arg=0, value=0, seq=0):
    return [(t_s, P.encode(P.Request(code, arg, value), seq))]


def _arm_then_fly(t_disarmed, t_arm, t_fly, t_end, seq0=0):
    """
    Return the schedule: stop with arm 0, then the arm edge at the stop pulse, then fly.

    The spin-up ramp is set to RAMP_S first: the pulses reach FLY_US RAMP_S after the edge.
    """
    return (_request(t_disarmed - 0.01, P.REQ_RAMP_MS, value=round(RAMP_S * 1e3), seq=250)
            + S.command_schedule(t_disarmed, t_arm, (1000,) * 4, False, seq0)
            + S.command_schedule(t_arm, t_fly, (1000,) * 4, True, seq0 + 50)
            + S.command_schedule(t_fly, t_end, FLY_US, True, seq0 + 100))


def _all_near(widths, want_us):
    return bool(widths) and all(abs(w - want_us) <= WIDTH_TOL_US for w in widths)


def test_boots_with_hello_then_telemetry_at_50_hz_and_stop_pulses_without_imu(board):
    sim = board(1.5)
    first_t, hello = sim.frames[0]
    assert isinstance(hello, P.Hello) and first_t < 0.005
    assert (hello.protocol, hello.fw_major, hello.telemetry_hz) == (P.PROTOCOL_VERSION, 1, 50)
    assert not hello.reset_flags & 0x08                  # power-up, not a watchdog reset
    tel = sim.messages(P.Telemetry)
    gaps = [b[0] - a[0] for a, b in zip(tel, tel[1:])]
    assert len(tel) >= 72 and max(abs(g - 0.020) for g in gaps) < 0.001
    ts = [m.t_us * 1e-6 for _, m in tel]                 # the firmware's own clock agrees
    mean_period_s = (ts[-1] - ts[0]) / (len(ts) - 1)
    assert mean_period_s == pytest.approx(0.020, abs=2e-5)
    for _, m in tel:                                     # no MPU6050 on the bus
        assert not m.flags & (P.FLAG_ARMED | P.FLAG_IMU_OK) and m.flags & P.FLAG_LINK_TIMEOUT
        assert m.esc_us == (1000,) * 4
    widths = [w for pin in range(4) for w in sim.pulse_widths(pin)]
    print(f'simavr stop pulse width: {min(widths):.1f} .. {max(widths):.1f} us '
          f'({len(widths)} pulses)')
    for pin in range(4):                                 # stop pulses from the first period
        rises = [t for t, _ in sim.pulses[pin]]
        assert rises[0] < 0.004 and _all_near(sim.pulse_widths(pin), STOP_US)
        assert max(b - a for a, b in zip(rises, rises[1:])) == pytest.approx(ESC_PERIOD_S,
                                                                             abs=2e-5)
    assert sim.resets == []                              # the IMU retries never hang the loop
    wde, wdp = 0x08, 0x27
    assert (sim.wdtcsr[-1][1] & (wde | wdp)) == wde | 0x03   # hardware watchdog on, 120 ms


def test_simulated_mpu6050_gives_imu_ok_and_the_accelerometer_tilt(board):
    sim = board(1.2, mpu_tilt_rad=(0.10, -0.05))
    writes = {reg: value for _, reg, value in sim.mpu_writes}
    assert writes[0x6B] == 0x01 and writes[0x1B] == 0x08 and writes[0x1C] == 0x08
    tel = sim.messages(P.Telemetry, 0.5)
    assert tel and all(m.flags & P.FLAG_IMU_OK for _, m in tel)
    for _, m in tel:                                     # tilt from gravity, gyro bias removed
        assert m.roll == pytest.approx(0.10, abs=2e-3)
        assert m.pitch == pytest.approx(-0.05, abs=2e-3)
        assert max(abs(m.p), abs(m.q), abs(m.r)) < 2e-3
    assert not any(m.flags & P.FLAG_ARMED for _, m in tel)   # no command: stays disarmed


def test_arms_on_the_edge_follows_commands_and_the_comms_watchdog_stops_and_latches(board):
    fly = _arm_then_fly(0.4, 0.6, 0.7, 1.2)
    # After the trip: arm-flag 1 commands without a fresh edge (latched), then 0 -> 1 re-arms.
    after = (S.command_schedule(1.5, 1.7, (1000,) * 4, True, 200)
             + S.command_schedule(1.7, 1.8, (1000,) * 4, False, 220)
             + S.command_schedule(1.8, 1.86, (1000,) * 4, True, 230)
             + S.command_schedule(1.86, 2.2, FLY_US, True, 240))
    sim = board(2.2, fly + after, mpu_tilt_rad=LEVEL)
    delivered = dict(zip((t for t, _ in fly + after), sim.delivered))
    assert len(sim.delivered) == len(fly + after)

    # Disarmed before the edge, armed after it, echoing each command's SEQ in the telemetry.
    assert all(not m.flags & P.FLAG_ARMED for _, m in sim.messages(P.Telemetry, 0.0, 0.6))
    flying = sim.messages(P.Telemetry, 0.75, 1.2)
    assert all(m.flags & P.FLAG_ARMED and m.esc_us == FLY_US for _, m in flying)
    arrivals = [(delivered[t], P.Parser().feed(f)[0].seq) for t, f in fly + after]
    for t, m in flying:                                  # the last command that had arrived
        before = [(ta, seq) for ta, seq in arrivals if ta < t]
        ok = {before[-1][1]} | ({before[-2][1]} if t - before[-1][0] < 0.001 else set())
        assert m.cmd_seq in ok
    # Each pin carries its own motor's pulse (D4..D7 = esc1..esc4), one period after arrival.
    t_fly = delivered[0.6] + RAMP_S      # the ramp from the edge has reached FLY_US
    for pin, want in enumerate(FLY_US):
        assert _all_near(sim.pulse_widths(pin, t_fly + ESC_PERIOD_S + 1e-4, 1.2), want)
        assert _all_near(sim.pulse_widths(pin, 0.0, 0.6), STOP_US)

    # Comms watchdog: the commands stop at t_last; the pins hold the commanded widths until
    # 100 ms - one period after it and carry the stop pulse from 100 ms on.
    t_last_cmd_line = max(t for t, _ in fly)
    t_last = delivered[t_last_cmd_line]
    for pin, want in enumerate(FLY_US):
        assert _all_near(sim.pulse_widths(pin, t_last + 0.003, t_last + COMMS_TIMEOUT_S
                                          - ESC_PERIOD_S), want)
        stops = [t for t, w in sim.pulses[pin] if t > t_last and abs(w - STOP_US) <= WIDTH_TOL_US]
        trip = stops[0] - t_last
        assert COMMS_TIMEOUT_S - ESC_PERIOD_S <= trip <= COMMS_TIMEOUT_S, trip
        assert _all_near(sim.pulse_widths(pin, stops[0], 1.5), STOP_US)
    print(f'simavr comms watchdog: stop pulse {trip * 1e3:.2f} ms after the last command')
    tripped = sim.messages(P.Telemetry, t_last + COMMS_TIMEOUT_S + 0.005, 1.5)
    assert tripped and all(
        m.flags & (P.FLAG_WD_TRIPPED | P.FLAG_LINK_TIMEOUT) == P.FLAG_WD_TRIPPED
        | P.FLAG_LINK_TIMEOUT and not m.flags & P.FLAG_ARMED and m.esc_us == (1000,) * 4
        for _, m in tripped)

    # Latched: arm-flag 1 commands after the trip do not re-arm; a fresh 0 -> 1 edge does.
    latched = sim.messages(P.Telemetry, 1.55, 1.7)
    assert latched and all(not m.flags & (P.FLAG_ARMED | P.FLAG_LINK_TIMEOUT)
                           and m.flags & P.FLAG_WD_TRIPPED for _, m in latched)
    rearmed = sim.messages(P.Telemetry, 1.81, 2.2)
    assert rearmed and all(m.flags & P.FLAG_ARMED and not m.flags & P.FLAG_WD_TRIPPED
                           for _, m in rearmed)
    t_full = delivered[1.8] + RAMP_S     # the ramp starts again at the new edge
    for pin, want in enumerate(FLY_US):
        assert _all_near(sim.pulse_widths(pin, 1.3, delivered[1.86] + 1e-4), STOP_US)
        assert _all_near(sim.pulse_widths(pin, t_full + ESC_PERIOD_S + 1e-4, 2.2), want)


def test_refuses_to_arm_without_imu_or_above_the_arming_pulse(board):
    no_imu = board(1.0, _arm_then_fly(0.3, 0.5, 0.6, 1.0))
    high = board(1.0, S.command_schedule(0.3, 0.5, (1000,) * 4, False)
                 + S.command_schedule(0.5, 1.0, FLY_US, True, 50), mpu_tilt_rad=LEVEL)
    for sim in (no_imu, high):
        assert all(not m.flags & P.FLAG_ARMED for _, m in sim.messages(P.Telemetry))
        for pin in range(4):
            assert _all_near(sim.pulse_widths(pin), STOP_US)
    assert all(not m.flags & P.FLAG_LINK_TIMEOUT for _, m in high.messages(P.Telemetry, 0.6))


def test_losing_the_imu_disarms_to_the_stop_pulse(board):
    sim = board(1.4, _arm_then_fly(0.3, 0.5, 0.6, 1.4), mpu_tilt_rad=LEVEL, mpu_off_s=1.0)
    assert all(m.flags & P.FLAG_ARMED for _, m in sim.messages(P.Telemetry, 0.7, 0.99))
    after = sim.messages(P.Telemetry, 1.01, 1.4)
    assert after and all(not m.flags & (P.FLAG_ARMED | P.FLAG_IMU_OK) for _, m in after)
    for pin in range(4):                                 # next 5 ms IMU read, next period
        assert _all_near(sim.pulse_widths(pin, 1.0 + 0.005 + ESC_PERIOD_S, 1.4), STOP_US)


def test_hung_i2c_bus_stops_the_motors_and_the_hardware_watchdog_resets_the_board(board):
    # The bus sticks at 1.0 s (the loop hangs in the next Wire transfer) and frees at 1.3 s.
    t_stuck, t_free = 1.0, 1.3
    schedule = _arm_then_fly(0.3, 0.5, 0.6, 2.4)
    sim = board(2.4, schedule, mpu_tilt_rad=LEVEL, i2c_stuck_s=(t_stuck, t_free))
    # The last command the loop can have applied arrived before the hang's first I2C read.
    t_cmd = max(t for t in sim.delivered if t < t_stuck + 0.005)
    first_reset = sim.resets[0]
    hang_to_reset = first_reset - t_stuck
    assert 0.110 <= hang_to_reset <= 0.140, hang_to_reset   # WDTO_120MS (simavr: 128 ms)
    for pin, want in enumerate(FLY_US):
        # The loop is hung, but the Timer1 half of the comms watchdog stops the motors
        # within 100 ms of the last command, before the hardware watchdog fires.
        highs = [t + w * 1e-6 for t, w in sim.pulses[pin] if t > t_stuck and w > STOP_US + 50]
        assert highs and max(highs) <= t_cmd + COMMS_TIMEOUT_S, max(highs) - t_cmd
        assert _all_near(sim.pulse_widths(pin, t_cmd + COMMS_TIMEOUT_S, 2.4), STOP_US)
    # Reset by the watchdog (repeatedly while the bus stays stuck), each boot says so.
    hellos = sim.messages(P.Hello, t_stuck)
    assert len(hellos) == len(sim.resets) >= 2
    assert all(h.reset_flags & 0x08 for _, h in hellos)
    assert max(sim.resets) < t_free + 0.140
    # Once the bus is free it boots for good: IMU ok, disarmed (commands with arm 1 and no
    # fresh edge do not re-arm), HW_RESET reported.
    back = sim.messages(P.Telemetry, max(sim.resets) + 0.5)
    assert back and all(m.flags & P.FLAG_IMU_OK and m.flags & P.FLAG_HW_RESET
                        and not m.flags & P.FLAG_ARMED for _, m in back)
    print(f'simavr hardware watchdog: reset {hang_to_reset * 1e3:.1f} ms after the bus hung; '
          f'stop pulse {(t_cmd + COMMS_TIMEOUT_S - max(highs)) * 1e3:.1f} ms before 100 ms')


def test_harness_reads_a_tilt_it_was_given(board):
    # The check above is not vacuous: another tilt gives other angles.
    sim = board(0.8, mpu_tilt_rad=(-0.3, 0.2))
    _, m = sim.messages(P.Telemetry)[-1]
    assert math.isclose(m.roll, -0.3, abs_tol=3e-3) and math.isclose(m.pitch, 0.2, abs_tol=3e-3)


def test_garbage_and_corrupted_frames_are_never_applied(board):
    # Flying at FLY_US, with garbage bursts, bit-flipped and truncated command frames asking
    # for 1900 us in between: the pins never carry 1900 us and the valid commands keep going.
    import random
    rng = random.Random(11)
    fly = _arm_then_fly(0.3, 0.5, 0.6, 1.6)
    bad, n_bad = [], 0
    for k in range(40):
        t = 0.61 + 0.02 * k + 0.008                      # between two valid commands
        frame = bytearray(P.encode(P.Command((1900,) * 4, True), 60 + k))
        if k % 3 == 0:
            frame[rng.randrange(2, len(frame))] ^= 1 << rng.randrange(8)
        elif k % 3 == 1:
            frame = frame[:rng.randrange(3, len(frame) - 1)]
        else:
            frame = bytes(rng.getrandbits(8) for _ in range(40)) + bytes(frame[:-2])
        bad.append((t, bytes(frame)))
        n_bad += 1
    sim = board(1.8, sorted(fly + bad, key=lambda x: x[0]), mpu_tilt_rad=LEVEL)
    assert sim.resets == [] and n_bad == 40
    t_full = 0.5 + RAMP_S + 0.01                         # edge + ramp
    tel = sim.messages(P.Telemetry, t_full, 1.6)
    assert len(tel) >= 40 and all(m.flags & P.FLAG_ARMED and m.esc_us == FLY_US
                                  for _, m in tel)
    assert all(100 <= m.cmd_seq < 150 for _, m in tel)   # bad frames carry SEQ 60..99
    for pin, want in enumerate(FLY_US):
        assert _all_near(sim.pulse_widths(pin, t_full, 1.6), want)
        assert max(sim.pulse_widths(pin, 0.61, 1.6)) < 1800
