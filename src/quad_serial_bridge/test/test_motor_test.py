"""
Motor order and direction from the gyro: each wiring fault of the virtual stand is found.

The stand is quad_plant_sim's model (StandAdapter, noise on) with the virtual Arduino's wiring
faults: ESC outputs swapped between two motors, a motor spinning the wrong way. One motor at a
time at 1200 us for 1.5 s under the firmware's spin-up ramp, the others at stop, as the
bridge's ~/motor_test runs it (the ROS test: test/test_stand_setup.py).
"""
import pytest

from quad_serial_bridge import motor_test as M
from quad_serial_bridge.firmware_logic import applied_at
from quad_serial_bridge.stand import StandAdapter


def _fly(motor, reversed_motors=(), swap=None, pulse=1200, seconds=1.5):
    stand = StandAdapter({}, reversed_motors=reversed_motors)
    motor_of_pin = [0, 1, 2, 3]
    if swap:
        a, b = swap
        motor_of_pin[a - 1], motor_of_pin[b - 1] = motor_of_pin[b - 1], motor_of_pin[a - 1]
    base, spin = [], []
    for _ in range(15):
        stand.advance((1000,) * 4)
        base.append(stand.measure()[1])
    cmd = [1000] * 4
    cmd[motor - 1] = pulse
    snap = ('armed', tuple(cmd), 0.0, 1.0, False, 1e9)       # armed at 0, ramp 1 s
    for k in range(int(seconds * 50)):
        pins = applied_at(snap, (k + 1) * 0.02)
        at_motors = [0] * 4
        for i, u in enumerate(pins):
            at_motors[motor_of_pin[i]] = u
        stand.advance(at_motors)
        spin.append(stand.measure()[1])
    return M.classify(motor, M.response(base, spin))


def _test_all(**fault):
    return M.summary([_fly(m, **fault) for m in (1, 2, 3, 4)])


def test_a_correct_stand_passes_every_motor():
    ok, text = _test_all()
    assert ok and text == 'motor 1: ok; motor 2: ok; motor 3: ok; motor 4: ok'


@pytest.mark.parametrize('motor', [1, 2, 3, 4])
def test_a_reversed_motor_is_named(motor):
    ok, text = _test_all(reversed_motors=(motor,))
    assert not ok and f'motor {motor} spins the wrong way' in text
    assert text.count('ok') == 3


@pytest.mark.parametrize('pair', [(2, 3), (1, 3), (1, 4)])
def test_swapped_motors_are_named_as_a_pair(pair):
    ok, text = _test_all(swap=pair)
    assert not ok and f'motors {pair[0]} and {pair[1]} are swapped' in text
    assert text.count(': ok') == 2


def test_a_dead_motor_gives_no_response():
    result = _fly(2, pulse=1000)
    assert not result.passed and 'no response' in result.reason


def test_signatures_follow_the_mixer_torques():
    # The expected signs are the mixer's (Eqs. 4-6): roll L b (w4^2 - w2^2), pitch
    # L b (w3^2 - w1^2), yaw d (w1^2 - w2^2 + w3^2 - w4^2), checked against its allocation.
    from quad_attitude_control.mixer import rotor_speeds_sq
    for motor, (axis, tilt, yaw) in M.SIGNATURES.items():
        torque = {'roll': 0.0, 'pitch': 0.0}
        torque[axis] = 0.01 * tilt
        # s_min 0, s_max 1e9 rad^2/s^2: far from saturation, the unconstrained allocation.
        w = rotor_speeds_sq(10.0, torque['roll'], torque['pitch'], 0.001 * yaw, 0.17,
                            1.34e-5, 5.8e-7, 0.0, 1e9)
        assert max(range(4), key=lambda i: w[i]) == motor - 1
