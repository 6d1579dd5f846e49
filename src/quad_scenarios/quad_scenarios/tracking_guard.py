"""
The tracking guard: a flight is stopped when an axis's error stays beyond a bound too long.

An identification (or any) flight with a controller that does not hold the stand (issue 26: a
PID limit-cycling +-150 deg in yaw) records nothing useful and strains a real stand. The rule,
one for the flight (setpoint_player) and for the acceptance of a gain set before it flies
(quad_identification.flight.identification_acceptance): tracking is lost when |setpoint -
attitude| of one axis (yaw wrapped to +-180 deg) was above `bound_deg` for longer than
`hold_s` in all within the last `window_s` (a limit cycle crosses the bound twice a period, so
a rule on one continuous stretch misses it: the tuned PID's +-150 deg yaw cycle never stays
above 60 deg for 1 s). The defaults let the identification scenario's 40 deg steps through
(the error starts at 40 deg and decays) and catch a controller that lost the axis.
"""
from collections import deque
import math

BOUND_DEG = 60.0
HOLD_S = 0.5
WINDOW_S = 2.0
AXES = ('roll', 'pitch', 'yaw')


def wrapped_error_deg(setpoint, attitude):
    """Return the per-axis error [deg] of two (roll, pitch, yaw) [rad], wrapped to +-180."""
    return tuple(math.degrees(math.remainder(r - y, 2.0 * math.pi))
                 for r, y in zip(setpoint, attitude))


class TrackingGuard:
    """Feed (t [s], setpoint, attitude) samples; `update` returns the reason once lost."""

    def __init__(self, bound_deg=BOUND_DEG, hold_s=HOLD_S, window_s=WINDOW_S):
        """Start with no axis beyond the bound."""
        self.bound_deg = float(bound_deg)
        self.hold_s = float(hold_s)
        self.window_s = float(window_s)
        self._beyond = [deque() for _ in AXES]     # (t, dt) of samples beyond the bound
        self._last_t = None

    def update(self, t_s, setpoint, attitude):
        """Return None while tracking holds, else one sentence naming the axis and the error."""
        dt = 0.0 if self._last_t is None else max(0.0, t_s - self._last_t)
        self._last_t = t_s
        for j, e in enumerate(wrapped_error_deg(setpoint, attitude)):
            beyond = self._beyond[j]
            if math.isfinite(e) and abs(e) > self.bound_deg:
                beyond.append((t_s, dt))
            while beyond and beyond[0][0] <= t_s - self.window_s:
                beyond.popleft()
            if sum(d for _, d in beyond) > self.hold_s:
                return (f'tracking lost: {AXES[j]} error {e:+.1f} deg, beyond '
                        f'+-{self.bound_deg:g} deg for more than {self.hold_s:g} s of the last '
                        f'{self.window_s:g} s (at t = {t_s:.2f} s)')
        return None


def first_loss(t, setpoints, attitudes, bound_deg=BOUND_DEG, hold_s=HOLD_S):
    """Return the guard's reason for a whole flight (arrays [K], [K,3], [K,3] rad), or None."""
    guard = TrackingGuard(bound_deg, hold_s)
    for tk, r, y in zip(t, setpoints, attitudes):
        reason = guard.update(float(tk), r, y)
        if reason:
            return reason
    return None
