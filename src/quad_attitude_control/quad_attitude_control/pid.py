"""
PID baseline (not in the paper; DESIGN 4.6): the reference the fuzzy variants are compared with.

u = kp e + I - kd * lowpass(measured rate - setpoint slope), derivative on measurement (a setpoint
step does not kick), I = integral of ki e clamped to +-pid_i_limit [N m]. Anti-windup by
conditional integration, as the FOPID's (variants.py): I is frozen while the output is at
+-torque_limit in the direction of the error, or while the last step's torque was cut (by the
torque limit or by the mixer's ESC range, `sat` = the sign of the cut) in that direction,
and while the error is outside the integration band, |e| >= I_BAND_RAD (0.10 rad, 5.7 deg).
A stand pinned on its stop by a gust beyond the actuators has its actuators unsaturated and a
35 deg error: without a band the suite-tuned PID's integral wound to its clamp there and the
return undershot by 15.6 deg (saturating_gust). At 0.25 rad (the fuzzy band |Kp e| >= 0.5 at
the input scale 2 /rad of the PID-equivalent fuzzy set) the PID still integrated on the way
into the stop and out of it, inside the band: the committed PID of 0fbedbb (roll Ki 1.2)
undershot the return 10.9 deg more than without integral, 3.1 deg at 0.10 rad. The narrower
band latched a constant torque until the band had a hold limit (below).
The band holds for at most variants.I_HOLD_MAX_S in a row (the kernel passes `band`): a
constant torque whose proportional-only error lies outside the band is a gust that does not
end, and the integral then takes it out (variants.py). Output [N m].
"""
from numba import njit

I_BAND_RAD = 0.10       # |e| [rad] at and beyond which the integral does not integrate


@njit(cache=True, inline='always')
def pid_step(e, rate_err, integ, dlp, ts, kp, ki, kd, d_coef, i_limit, u_limit, sat, band):
    """
    Return (u [N m], new integral, new filtered rate) of one PID step (`sat`: see above).

    band: the integration band holds the integral this step (|e| >= I_BAND_RAD, for at most
    variants.I_HOLD_MAX_S in a row: the kernel keeps that time).

    u is not limited here: the kernel clamps every variant's torque to +-u_limit in one place
    and takes the sign of the cut from there.
    """
    dlp = dlp + d_coef * (rate_err - dlp)
    u_free = kp * e + integ + kd * dlp
    saturated = ((abs(u_free) >= u_limit and u_free * e > 0.0) or sat * e > 0.0 or band)
    if not saturated:
        integ = min(max(integ + ts * ki * e, -i_limit), i_limit)
    u = kp * e + integ + kd * dlp
    return u, integ, dlp
