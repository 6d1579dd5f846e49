"""
The supply voltage in the mixer's voltage term: `battery_v`, or the stand's measured battery.

The mixer turns rotor speeds into pulse widths through the battery voltage (mixer.esc_pulse:
duty = (R_m d w^2 / K_tm + K_em w) / V_bat). A 4S pack sags from 16.8 V to ~14 V over a flight;
flown at a fixed 16.8 V the same command then drives the motors ~17 % weaker than the law
asked. With `battery_source: measured` (the default) the controller takes the voltage from
`battery` (sensor_msgs/BatteryState; serial_bridge publishes it when the board's battery sense is
on), low-passed over `battery_filter_s`, and uses `battery_v` while there is no reading, once the
last one is older than `battery_timeout_s`, or when a reading is implausible (outside
PLAUSIBLE x battery_v: a wrong divider, a different pack), each said in /diagnostics.
`battery_source: fixed` ignores the topic. The simulator publishes no battery, so simulated
flights use `battery_v` either way.
"""
import math

from . import params as prm

SOURCES = ('measured', 'fixed')
PLAUSIBLE = (0.5, 1.2)      # a reading is used only within these fractions of battery_v

SPECS = {s.name: s for s in (
    prm.ParamSpec('battery_source', 'string', 'measured', 0, 0, '',
                  "Voltage of the mixer's voltage term: measured (the battery topic, "
                  'low-passed; battery_v while no fresh, plausible reading: within '
                  f'{PLAUSIBLE[0]:g} .. {PLAUSIBLE[1]:g} x battery_v) or fixed (battery_v)'),
    prm.ParamSpec('battery_timeout_s', 'double', 3.0, 0.1, 60.0, 's',
                  'A battery reading older than this is stale: battery_v is used again'),
    prm.ParamSpec('battery_filter_s', 'double', 2.0, 0.0, 60.0, 's',
                  'Time constant of the low-pass on the battery readings (0: none)'),
)}


def check(name, value):
    """Return why `value` is not valid for `name`, or None."""
    spec = SPECS[name]
    if spec.kind == 'string':
        return None if value in SOURCES else (
            f'{name} must be one of {", ".join(SOURCES)}, not {value!r}.')
    if not (isinstance(value, (int, float)) and spec.lo <= value <= spec.hi):
        return f'{name} must be within {spec.lo:g} .. {spec.hi:g} {spec.unit}, not {value!r}.'
    return None


class SupplyVoltage:
    """The voltage to fly with, from the readings seen so far (times in seconds, monotonic)."""

    def __init__(self, source='measured', nominal_v=16.8, timeout_s=3.0, filter_s=2.0):
        """Start with no reading: the nominal voltage (battery_v) is in use."""
        self.configure(source, nominal_v, timeout_s, filter_s)
        self._filtered = None
        self._last_t = None
        self._last_reading = None
        self._rejected = None

    def configure(self, source, nominal_v, timeout_s, filter_s):
        """Set the parameters; the readings seen so far are kept."""
        self.source, self.nominal_v = source, float(nominal_v)
        self.timeout_s, self.filter_s = float(timeout_s), float(filter_s)

    def reading(self, volts, t):
        """Take one battery reading [V] at time `t` [s]; a non-finite one is ignored."""
        if not math.isfinite(volts):
            return
        lo, hi = (f * self.nominal_v for f in PLAUSIBLE)
        if not lo <= volts <= hi:
            self._rejected = (volts, t)
            return
        self._rejected = None
        if self._filtered is None or self._last_t is None or t - self._last_t > self.timeout_s:
            self._filtered = float(volts)
        elif self.filter_s > 0.0:
            self._filtered += -math.expm1(-(t - self._last_t) / self.filter_s) * (
                volts - self._filtered)
        else:
            self._filtered = float(volts)
        self._last_t = t
        self._last_reading = float(volts)

    def state(self, t):
        """
        Return (volts, why, warn) at time `t`.

        volts: what the mixer uses; why: a short text for /diagnostics; warn: True when a
        measured voltage was expected from what was seen and cannot be used.
        """
        if self.source == 'fixed':
            return self.nominal_v, 'battery_v (battery_source fixed)', False
        if self._rejected is not None and t - self._rejected[1] <= self.timeout_s:
            return (self.nominal_v, f'battery_v: reading {self._rejected[0]:.2f} V is outside '
                    f'{PLAUSIBLE[0]:g} .. {PLAUSIBLE[1]:g} x battery_v {self.nominal_v:g} V',
                    True)
        if self._last_t is None:
            return self.nominal_v, 'battery_v (no battery reading)', False
        age = t - self._last_t
        if age > self.timeout_s:
            return (self.nominal_v, f'battery_v: last battery reading {age:.1f} s old', True)
        return self._filtered, 'measured', False
