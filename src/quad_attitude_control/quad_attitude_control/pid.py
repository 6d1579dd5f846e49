"""
PID baseline (not in the paper; DESIGN 4.6): the reference the fuzzy variants are compared with.

u = kp e + I - kd * lowpass(measured rate - setpoint slope), derivative on measurement (a setpoint
step does not kick), I = integral of ki e clamped to +-pid_i_limit [N m] and frozen while the
output saturates in the direction of the error (anti-windup). Output [N m].
"""
from numba import njit


@njit(cache=True, inline='always')
def pid_step(e, rate_err, integ, dlp, ts, kp, ki, kd, d_coef, i_limit, u_limit):
    """Return (u [N m], new integral, new filtered rate) of one PID step."""
    dlp = dlp + d_coef * (rate_err - dlp)
    u_free = kp * e + integ + kd * dlp
    saturated = abs(u_free) >= u_limit and u_free * e > 0.0
    if not saturated:
        integ = min(max(integ + ts * ki * e, -i_limit), i_limit)
    u = kp * e + integ + kd * dlp
    u = min(max(u, -u_limit), u_limit)
    return u, integ, dlp
