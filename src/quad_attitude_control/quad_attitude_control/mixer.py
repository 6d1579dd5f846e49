"""
Mixer of Eqs. (3)-(6) ('+' configuration) and the inverse motor map to ESC pulse widths.

Torque convention (rotor speeds w1..w4, b thrust and d drag constants, L arm length):
U1 = b sum w_i^2, tau_roll = L b (w4^2 - w2^2), tau_pitch = L b (w3^2 - w1^2),
tau_yaw = d (w1^2 - w2^2 + w3^2 - w4^2). Recorded interpretation: Eq. (15) multiplies U2, U3 by
L again although Eqs. (4)-(5) already contain L; here U2, U3 are the torques [N m] (L once).
Inverse motor map: the steady state of the DC motor (Table 2), K_tm (V duty - K_em w) / R_m =
d w^2, gives duty = (R_m d w^2 / K_tm + K_em w) / V; the ESC pulse is linear in duty between
esc_duty0_us (duty 0) and esc_duty1_us (duty 1), clamped to [esc_min_us, esc_max_us].
Desaturation: the rotor speeds are solved inside the range [esc_min_us, esc_max_us] maps to
(`speed_sq_at_pulse`), keeping roll and pitch exact and giving up yaw first, then thrust;
`mix_saturating` also returns, per axis, the torque it could not allocate (the law's
anti-windup reads it).
"""
import math

import numpy as np
from numba import njit


@njit(cache=True, inline='always')
def rotor_speeds_sq(u1, t_roll, t_pitch, t_yaw, arm, b, d, s_min, s_max):
    """
    Return w1^2..w4^2 [rad^2/s^2] solving Eqs. (3)-(6) inside [s_min, s_max] by priority.

    In units of w^2: a = U1 / b, y = tau_yaw / d, r = tau_roll / (L b), p = tau_pitch / (L b);
    s1 = (s13 - p)/2, s3 = (s13 + p)/2, s2 = (s24 - r)/2, s4 = (s24 + r)/2 with
    s13 + s24 = a (thrust) and s13 - s24 = y (yaw). Every rotor within [s_min, s_max] needs
    s13 in [2 s_min + |p|, 2 s_max - |p|] and s24 in [2 s_min + |r|, 2 s_max - |r|]. When the
    command is not feasible, roll and pitch are kept exactly (reduced only if one alone exceeds
    the range), yaw is given up first, then thrust (PX4's priority): a is clipped to the
    thrusts the two pairs can make, then y to what is left at that thrust. A feasible command
    gives the unconstrained solution bit for bit.
    """
    s1, s2, s3, s4, _, _, _ = mix_saturating(u1, t_roll, t_pitch, t_yaw, arm, b, d, s_min,
                                             s_max)
    return s1, s2, s3, s4


@njit(cache=True, inline='always')
def mix_saturating(u1, t_roll, t_pitch, t_yaw, arm, b, d, s_min, s_max):
    """
    Return (w1^2..w4^2, x_roll, x_pitch, x_yaw): `rotor_speeds_sq` and what it gave up.

    x_axis = requested - allocated torque of the axis in the mixer's units of w^2 (r, p, y of
    `rotor_speeds_sq`; the torque is L b x for roll and pitch, d x for yaw): exactly 0 where
    the axis got what it asked for; else its sign is the direction in which the axis cannot
    follow (usually that of the request; yaw can also be pushed off a zero request so that
    roll and pitch fit). The anti-windup of the law reads its sign (variants.py).
    """
    a = u1 / b
    y0 = t_yaw / d
    r0 = t_roll / (arm * b)
    p0 = t_pitch / (arm * b)
    span = s_max - s_min
    p = min(max(p0, -span), span)
    r = min(max(r0, -span), span)
    lo13 = 2.0 * s_min + abs(p)
    hi13 = 2.0 * s_max - abs(p)
    lo24 = 2.0 * s_min + abs(r)
    hi24 = 2.0 * s_max - abs(r)
    a = min(max(a, lo13 + lo24), hi13 + hi24)
    y = min(max(y0, max(2.0 * lo13 - a, a - 2.0 * hi24)), min(2.0 * hi13 - a, a - 2.0 * lo24))
    s13 = 0.5 * (a + y)
    s24 = 0.5 * (a - y)
    s1 = min(max(0.5 * (s13 - p), s_min), s_max)
    s3 = min(max(0.5 * (s13 + p), s_min), s_max)
    s2 = min(max(0.5 * (s24 - r), s_min), s_max)
    s4 = min(max(0.5 * (s24 + r), s_min), s_max)
    return s1, s2, s3, s4, r0 - r, p0 - p, y0 - y


def speed_sq_at_pulse(us, d, k_tm, k_em, r_m, v_bat, us0, us1):
    """Return the steady-state w^2 [rad^2/s^2] of ESC pulses (inverse of `esc_pulse`; numpy)."""
    duty = np.maximum((us - us0) / (us1 - us0), 0.0)
    c = r_m * d / k_tm
    w = 2.0 * duty * v_bat / (k_em + np.sqrt(k_em * k_em + 4.0 * c * duty * v_bat))
    return w * w


@njit(cache=True, inline='always')
def esc_pulse(w_sq, d, k_tm, k_em, r_m, v_bat, us0, us1, us_min, us_max):
    """Return the ESC pulse [us] that holds rotor speed sqrt(w_sq) in steady state."""
    w = math.sqrt(w_sq)
    duty = (r_m * d * w_sq / k_tm + k_em * w) / v_bat
    us = us0 + duty * (us1 - us0)
    return min(max(us, us_min), us_max)
