"""
What the bridge accepts as an /esc_command (pure, no rclpy).

A command is the four pulse widths [us] of esc1..esc4, taken by joint name (the order of the
names in the message does not matter), each finite and within [PULSE_MIN_US, PULSE_MAX_US],
the RC pulse range of any ESC (and the widest the bridge's esc_*_us limits were ever allowed).
Anything else cannot be a pulse for any ESC set-up (NaN, 1e30, 65536.7, a throttle fraction of
0..1, rad/s) and is a fault (docs/serial_protocol.md, "Safety"): the
bridge stops every motor, it does not guess. PX4 and Betaflight treat an actuator input they
cannot trust the same way (failsafe). A valid pulse is then capped to [esc_min_us,
esc_max_us]: those are the user's envelope, which may be tightened in flight (issue 15), and
a tighter cap must cap the next frame, not stop the stand.
"""
import math

from quad_attitude_control.interface import ESC_NAMES

PULSE_MIN_US = 800.0    # the RC pulse range of any ESC [us]
PULSE_MAX_US = 2200.0


def by_name(names, efforts):
    """
    Return (esc_us tuple in esc1..esc4 order, None) or (None, why the message is refused).

    names, efforts: the JointState's name and effort lists (one effort per name).
    """
    names, efforts = list(names), list(efforts)
    if len(efforts) != len(ESC_NAMES) or len(names) != len(ESC_NAMES):
        return None, ('needs 4 names esc1..esc4 and 4 efforts [us], got %d names and %d '
                      'efforts' % (len(names), len(efforts)))
    unknown = sorted(set(n for n in names if n not in ESC_NAMES))
    if unknown:
        return None, 'unknown joint name(s) %s (esc1..esc4 only)' % ', '.join(
            repr(n) for n in unknown)
    if len(set(names)) != len(names):
        twice = sorted(set(n for n in names if names.count(n) > 1))
        return None, 'joint name(s) %s given twice' % ', '.join(twice)
    index = {n: i for i, n in enumerate(names)}
    return tuple(efforts[index[n]] for n in ESC_NAMES), None


def value_problem(esc_us, low_us, high_us):
    """Return why the pulses esc_us [us] are not all finite within [low_us, high_us] (or None)."""
    for name, u in zip(ESC_NAMES, esc_us):
        if not math.isfinite(u):
            return '%s = %r is not finite' % (name, u)
        if not low_us <= u <= high_us:
            return '%s = %.6g us is outside [%g, %g] us' % (name, u, low_us, high_us)
    return None
