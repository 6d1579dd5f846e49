"""
Motor order and spin direction from the gyro's response to one motor at a time (pure).

The mixer of Eqs. (3)-(6) ('+' frame, quad_attitude_control.mixer) expects from motor i alone,
with b the thrust and d the drag constant: roll torque L b (w4^2 - w2^2), pitch torque
L b (w3^2 - w1^2), yaw reaction d (w1^2 - w2^2 + w3^2 - w4^2). So each motor has a signature
(tilt axis, tilt sign, yaw sign): 1 = (pitch, -, +), 2 = (roll, -, -), 3 = (pitch, +, +),
4 = (roll, +, -). A motor spinning the wrong way (its propeller pushes down) gives the opposite
tilt and yaw; two swapped motors give each other's signatures.

The response is the integral of the body rates p, q, r [rad/s] over the spin, minus the
baseline rates measured just before it, up to the moment the tilt change first reaches
TILT_WINDOW_RAD (before the stand reaches its stops and the axes couple).
"""
from dataclasses import dataclass

SIGNATURES = {1: ('pitch', -1, 1), 2: ('roll', -1, -1), 3: ('pitch', 1, 1), 4: ('roll', 1, -1)}
TILT_WINDOW_RAD = 0.15      # judge the response before the stand tilts further than this
MIN_TILT_RAD = 0.02         # a smaller tilt change is no response
MIN_YAW_RAD = 0.005         # a smaller yaw change leaves the direction undecided
MAX_PULSE_US = 1300         # motor test cap
MAX_DURATION_S = 3.0


@dataclass
class Result:
    """One motor's verdict."""

    motor: int
    passed: bool
    reason: str
    response: tuple         # (roll, pitch, yaw) change [rad] in the judged window
    behaves_as: int = 0     # the motor whose signature it showed (0: none)


def response(baseline, spin, dt_s=0.02, window_rad=TILT_WINDOW_RAD):
    """
    Return (d_roll, d_pitch, d_yaw) [rad]: the rate integral of `spin` minus the baseline.

    baseline, spin: sequences of (p, q, r) [rad/s], one per telemetry sample (dt_s apart).
    Integration stops when |d_roll| or |d_pitch| first reaches window_rad.
    """
    n = max(len(baseline), 1)
    bias = [sum(s[k] for s in baseline) / n for k in range(3)] if baseline else [0.0] * 3
    acc = [0.0, 0.0, 0.0]
    for rates in spin:
        for k in range(3):
            acc[k] += (rates[k] - bias[k]) * dt_s
        if max(abs(acc[0]), abs(acc[1])) >= window_rad:
            break
    return tuple(acc)


def signature(resp):
    """Return (axis, tilt sign, yaw sign or 0) of a response, or None when there is none."""
    d_roll, d_pitch, d_yaw = resp
    if max(abs(d_roll), abs(d_pitch)) < MIN_TILT_RAD:
        return None
    axis, tilt = ('roll', d_roll) if abs(d_roll) >= abs(d_pitch) else ('pitch', d_pitch)
    yaw = 0 if abs(d_yaw) < MIN_YAW_RAD else (1 if d_yaw > 0 else -1)
    return axis, 1 if tilt > 0 else -1, yaw


def classify(motor, resp):
    """Return the Result of `motor` (1..4) from its response (d_roll, d_pitch, d_yaw) [rad]."""
    want = SIGNATURES[motor]
    got = signature(resp)
    if got is None:
        return Result(motor, False, f'motor {motor}: no response (check its ESC power, signal '
                      'wire and throttle calibration)', resp)
    axis, tilt, yaw = got
    if got == want:
        return Result(motor, True, f'motor {motor}: ok', resp, motor)
    if (axis, tilt) == want[:2] and yaw == 0:
        return Result(motor, False, f'motor {motor}: tilts the right way but the yaw reaction '
                      'is too small to tell its spin direction (raise motor_test.pulse_us)',
                      resp, motor)
    if (axis, -tilt, -yaw) == want:
        return Result(motor, False, f'motor {motor} spins the wrong way (its propeller pushes '
                      'down): swap two of its three motor wires, or set the direction in the '
                      'ESC', resp)
    if (axis, tilt) == want[:2]:
        return Result(motor, False, f'motor {motor}: yaw reaction has the wrong sign: the motor '
                      'spins the wrong way for its propeller (fit the propeller for the other '
                      'direction, or reverse the motor and its propeller)', resp)
    for other, sig in SIGNATURES.items():
        if other != motor and (axis, tilt) == sig[:2] and yaw in (0, sig[2]):
            return Result(motor, False, f'motor {motor}: output {motor} drives the position of '
                          f'motor {other}', resp, other)
    return Result(motor, False, f'motor {motor}: unexpected response (roll {resp[0]:+.3f}, '
                  f'pitch {resp[1]:+.3f}, yaw {resp[2]:+.3f} rad)', resp)


def summary(results):
    """Return (all passed, one message): per motor verdicts, swapped pairs named once."""
    lines = []
    by_motor = {r.motor: r for r in results}
    named = set()
    for r in results:
        other = r.behaves_as
        if not r.passed and other and other != r.motor and other in by_motor \
                and by_motor[other].behaves_as == r.motor:
            pair = tuple(sorted((r.motor, other)))
            if pair not in named:
                named.add(pair)
                lines.append(f'motors {pair[0]} and {pair[1]} are swapped: exchange the signal '
                             f'wires of outputs D{pair[0] + 3} and D{pair[1] + 3} (or the motors)')
            continue
        lines.append(r.reason)
    return all(r.passed for r in results), '; '.join(lines)
