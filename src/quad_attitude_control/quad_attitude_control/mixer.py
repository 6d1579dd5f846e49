"""
Mixer of Eqs. (3)-(6) ('+' configuration) and the inverse motor map to ESC pulse widths.

Torque convention (rotor speeds w1..w4, b thrust and d drag constants, L arm length):
U1 = b sum w_i^2, tau_roll = L b (w4^2 - w2^2), tau_pitch = L b (w3^2 - w1^2),
tau_yaw = d (w1^2 - w2^2 + w3^2 - w4^2). Recorded interpretation: Eq. (15) multiplies U2, U3 by
L again although Eqs. (4)-(5) already contain L; here U2, U3 are the torques [N m] (L once).
Inverse motor map: the steady state of the DC motor (Table 2), K_tm (V duty - K_em w) / R_m =
d w^2, gives duty = (R_m d w^2 / K_tm + K_em w) / V; the ESC pulse is linear in duty between
esc_duty0_us (duty 0) and esc_duty1_us (duty 1), clamped to [esc_min_us, esc_max_us].
"""
import math

from numba import njit


@njit(cache=True, inline='always')
def rotor_speeds_sq(u1, t_roll, t_pitch, t_yaw, arm, b, d):
    """Return w1^2..w4^2 [rad^2/s^2] solving Eqs. (3)-(6), each clipped at 0."""
    a = u1 / b
    y = t_yaw / d
    r = t_roll / (arm * b)
    p = t_pitch / (arm * b)
    s13 = 0.5 * (a + y)
    s24 = 0.5 * (a - y)
    s1 = max(0.5 * (s13 - p), 0.0)
    s3 = max(0.5 * (s13 + p), 0.0)
    s2 = max(0.5 * (s24 - r), 0.0)
    s4 = max(0.5 * (s24 + r), 0.0)
    return s1, s2, s3, s4


@njit(cache=True, inline='always')
def esc_pulse(w_sq, d, k_tm, k_em, r_m, v_bat, us0, us1, us_min, us_max):
    """Return the ESC pulse [us] that holds rotor speed sqrt(w_sq) in steady state."""
    w = math.sqrt(w_sq)
    duty = (r_m * d * w_sq / k_tm + k_em * w) / v_bat
    us = us0 + duty * (us1 - us0)
    return min(max(us, us_min), us_max)
