"""
FOPID on the fuzzy output (DESIGN 4.3, [I-5]): u = K1 w + K2 I^lambda w + K3 D^mu w.

Index 1 is proportional, 2 integral, 3 derivative as the text defines K1, K2, K3. The nonlinear
variant (Eq. 23) replaces each term K_i x by F_i(x) of nonlinear.py. The derivative term is
low-passed (first order, d_filter_hz). Anti-windup: the integrators of I^lambda are frozen while
the last step's torque was cut in the direction of w (conditional integration, variants.py);
they are never clamped (fractional.integral_step says why).
"""
from numba import njit

from .fractional import derivative_step, integral_step
from .nonlinear import nonlinear_term


@njit(cache=True, inline='always')
def fopid_terms(p, o_d, o_i, m, s_d, s_i, w, first, ts, hold, d_coef, lp_idx):
    """Return (w, I^lambda w, filtered D^mu w) and advance the operator memories."""
    dw = derivative_step(p, o_d, m, s_d, w, first, ts)
    if d_coef > 0.0:
        dw = m[lp_idx] + d_coef * (dw - m[lp_idx])
        m[lp_idx] = dw
    iw = integral_step(p, o_i, m, s_i, w, ts, hold)
    return w, iw, dw


@njit(cache=True, inline='always')
def combine_linear(w, iw, dw, k1, k2, k3):
    """Return K1 w + K2 I^lambda w + K3 D^mu w (FOPID, [I-5])."""
    return k1 * w + k2 * iw + k3 * dw


@njit(cache=True, inline='always')
def combine_nonlinear(w, iw, dw, p, o, zone):
    """Return F1(w) + F2(I^lambda w) + F3(D^mu w) of Eq. (23); p[o:o+12] = K11, K12, .. beta3."""
    return (nonlinear_term(w, p[o], p[o + 1], p[o + 2], p[o + 3], zone)
            + nonlinear_term(iw, p[o + 4], p[o + 5], p[o + 6], p[o + 7], zone)
            + nonlinear_term(dw, p[o + 8], p[o + 9], p[o + 10], p[o + 11], zone))
