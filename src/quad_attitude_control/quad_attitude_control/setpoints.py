"""
The setpoint schedule: what /attitude_setpoint asked for, applied at its stamp, checked first.

A setpoint takes effect at its header stamp (interface.py; zero = now). Before it is queued:
- a non-finite component (NaN, inf) refuses the whole setpoint: there is no direction to keep,
  so the last one stays in effect; counted as `refused`;
- roll and pitch beyond +-`setpoint_max_tilt_rad` (default 30 deg, serial_bridge's arm limit,
  inside the stand's 35 deg stops) are clamped to it; counted as `clamped`. Clamped rather than
  held: a setpoint beyond the envelope still says where the user wants the stand (a scenario's
  40 deg step), and its stamp says when; holding the last would silently fly the old attitude
  and skip the step, clamping flies as far as the envelope allows, at the right time, and says
  so. A 1e30 rad roll becomes 30 deg, not the law's saturated extreme.
- yaw is free: any finite yaw is wrapped to (-pi, pi] (exact: math.remainder), as the law wraps
  the yaw error.
The queue of future setpoints is sorted by stamp (bisect insertion, no re-sort: 20 000
far-future setpoints re-sorted a list each time and held up /esc_command for 223 ms) and holds
at most `setpoint_queue_max` entries (default 1000; config/scenarios/pulse_10min has 260
changes). When it is full the latest-stamped entry goes (the new one if it is the latest): the
setpoints due soonest are the ones the stand flies next; counted as `dropped`. Pure: no rclpy.
"""
import bisect
import math

from . import params as prm

SPECS = {s.name: s for s in (
    prm.ParamSpec('setpoint_max_tilt_rad', 'double', 0.5236, 0.01, 1.5, 'rad',
                  'Roll and pitch setpoints beyond +-this are clamped to it (with a warning); '
                  'default 30 deg, the arm limit of serial_bridge, inside the 35 deg stops'),
    prm.ParamSpec('setpoint_queue_max', 'int', 1000, 1, 100000, '',
                  'Most future setpoints held; when full the latest-stamped one is dropped '
                  '(counted in /diagnostics)'),
)}


def check(name, value):
    """Return why `value` is not valid for `name`, or None."""
    spec = SPECS[name]
    kind = int if spec.kind == 'int' else (int, float)
    if isinstance(value, bool) or not isinstance(value, kind) or not (
            spec.lo <= value <= spec.hi):
        return f'{name} must be within {spec.lo:g} .. {spec.hi:g} {spec.unit}, not {value!r}.'
    return None


def wrap(angle):
    """Return `angle` [rad] wrapped to (-pi, pi]."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


class SetpointSchedule:
    """Setpoints applied by stamp: the newest one whose stamp is not after the sample time."""

    def __init__(self, max_tilt_rad=0.5236, queue_max=1000):
        """Start at zero attitude with an empty queue."""
        self.current = (0.0, 0.0, 0.0)
        self.max_tilt_rad = float(max_tilt_rad)
        self.queue_max = int(queue_max)
        self._stamps = []
        self._values = []
        self.refused = self.clamped = self.dropped = 0

    def configure(self, max_tilt_rad, queue_max):
        """Set the limits; a shorter queue drops its latest entries (counted)."""
        self.max_tilt_rad, self.queue_max = float(max_tilt_rad), int(queue_max)
        extra = len(self._stamps) - self.queue_max
        if extra > 0:
            del self._stamps[-extra:], self._values[-extra:]
            self.dropped += extra

    def __len__(self):
        """Return the number of queued (future) setpoints."""
        return len(self._stamps)

    def check(self, value):
        """
        Return (setpoint or None, what was done): 'ok', 'clamped' or 'refused (why)'.

        `value` is (roll, pitch, yaw) [rad]; see the module docstring.
        """
        roll, pitch, yaw = value
        roll, pitch, yaw = float(roll), float(pitch), float(yaw)
        if not (math.isfinite(roll) and math.isfinite(pitch) and math.isfinite(yaw)):
            return None, 'refused (not finite)'
        lim = self.max_tilt_rad
        if -lim <= roll <= lim and -lim <= pitch <= lim:
            return (roll, pitch, wrap(yaw)), 'ok'
        return (min(max(roll, -lim), lim), min(max(pitch, -lim), lim), wrap(yaw)), 'clamped'

    def add(self, stamp_ns, value):
        """
        Check and queue a setpoint [rad] taking effect at stamp_ns (0 = immediately).

        Return what was done: 'ok', 'clamped', 'refused (why)' or 'dropped' (queue full).
        """
        setpoint, what = self.check(value)
        if setpoint is None:
            self.refused += 1
            return what
        if what == 'clamped':
            self.clamped += 1
        if stamp_ns == 0:
            self._stamps.clear()
            self._values.clear()
            self.current = setpoint
            return what
        if len(self._stamps) >= self.queue_max:
            self.dropped += 1
            if stamp_ns >= self._stamps[-1]:
                return 'dropped'
            self._stamps.pop()
            self._values.pop()
        # After any equal stamps: of two setpoints for one instant the later-sent wins.
        i = bisect.bisect_right(self._stamps, stamp_ns)
        self._stamps.insert(i, stamp_ns)
        self._values.insert(i, setpoint)
        return what

    def at(self, t_ns):
        """Return the setpoint in effect at t_ns (roll, pitch, yaw), consuming the due ones."""
        due = bisect.bisect_right(self._stamps, t_ns)
        if due:
            self.current = self._values[due - 1]
            del self._stamps[:due], self._values[:due]
        return self.current
