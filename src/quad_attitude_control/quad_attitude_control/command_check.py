"""
What an /esc_command is, for every node that flies one (pure, no rclpy).

Part of the topic contract (interface.py): serial_bridge and plant_sim both take a command
through it, so the controller cannot tell them apart (DESIGN section 3). It sits in the
interface layer, below both: the packages depend law -> plant -> bridge, so plant_sim may not
import the bridge, and the rule of a topic belongs with the topic's contract, not with the
simulator the bridge happens to depend on.

A command is the four pulse widths [us] of esc1..esc4, taken by joint name (the order of the
names in the message does not matter), each finite and within [PULSE_MIN_US, PULSE_MAX_US],
the RC pulse range of any ESC (and the widest the bridge's esc_*_us limits were ever allowed).
Anything else cannot be a pulse for any ESC set-up (NaN, 1e30, 65536.7, a throttle fraction of
0..1, rad/s) and is a fault (docs/serial_protocol.md, "Safety"): the bridge stops every motor,
it does not guess, and plant_sim's simulated motors take the stop pulse the same way. PX4 and
Betaflight treat an actuator input they cannot trust the same way (failsafe). A valid pulse
is then capped to [esc_min_us, esc_max_us]: those are the user's envelope, which may be
tightened in flight (issue 15), and a tighter cap must cap the next frame, not stop the stand.
"""
import math

from .interface import ESC_NAMES

PULSE_MIN_US = 800.0    # the RC pulse range of any ESC [us]
PULSE_MAX_US = 2200.0


def name_order(names):
    """
    Return (positions of esc1..esc4 in `names`, None) or (None, why the names are refused).

    names: the JointState's name list (4 distinct names esc1..esc4, any order).
    """
    names = list(names)
    if len(names) != len(ESC_NAMES):
        return None, 'needs 4 names esc1..esc4, got %d' % len(names)
    unknown = sorted(set(n for n in names if n not in ESC_NAMES))
    if unknown:
        return None, 'unknown joint name(s) %s (esc1..esc4 only)' % ', '.join(
            repr(n) for n in unknown)
    if len(set(names)) != len(names):
        twice = sorted(set(n for n in names if names.count(n) > 1))
        return None, 'joint name(s) %s given twice' % ', '.join(twice)
    return tuple(names.index(n) for n in ESC_NAMES), None


def by_name(names, efforts):
    """
    Return (esc_us tuple in esc1..esc4 order, None) or (None, why the message is refused).

    names, efforts: the JointState's name and effort lists (one effort per name).
    """
    names, efforts = list(names), list(efforts)
    if len(efforts) != len(ESC_NAMES) or len(names) != len(ESC_NAMES):
        return None, ('needs 4 names esc1..esc4 and 4 efforts [us], got %d names and %d '
                      'efforts' % (len(names), len(efforts)))
    order, problem = name_order(names)
    if problem:
        return None, problem
    return tuple(efforts[i] for i in order), None


def value_problem(esc_us, low_us, high_us):
    """Return why the pulses esc_us [us] are not all finite within [low_us, high_us] (or None)."""
    for name, u in zip(ESC_NAMES, esc_us):
        if not math.isfinite(u):
            return '%s = %r is not finite' % (name, u)
        if not low_us <= u <= high_us:
            return '%s = %.6g us is outside [%g, %g] us' % (name, u, low_us, high_us)
    return None
