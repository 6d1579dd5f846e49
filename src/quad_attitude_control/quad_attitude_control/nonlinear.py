"""
Nonlinear gain of the nonlinear FOPID, Eq. (23).

F(x) = kappa(x) |x|^beta sign(x), kappa(x) = K1 + K2 / (1 + exp(alpha x^2)), so kappa lies in
[K1, K1 + K2/2]: K1 + K2/2 at x = 0, towards K1 for large |x|. The logistic is computed as
exp(-z) / (1 + exp(-z)) with z = alpha x^2 >= 0, which never overflows. For beta < 1 the slope of
|x|^beta is infinite at 0 (chattering around the set point), so inside |x| < zone (parameter
nl_linear_zone, default 1e-3) |x|^beta is replaced by the chord zone^beta |x| / zone, which is
continuous at the zone's edge. beta = 1 gives |x| exactly (not exp(log |x|)), so the nested
point K_i2 = 0, alpha_i = 0, beta_i = 1 flies bit for bit as the linear FOPID K_i1 x (DESIGN §7).

exp and the power are vexp.exp1 / vexp.pow_pos (within 1e-14 relative of libm), so the term
vectorises inside the batch kernel's loop over candidates; this scalar function is the same
code the kernel inlines.
"""
from numba import njit

from .vexp import exp1, pow_pos


@njit(cache=True, inline='always')
def kappa(x, k1, k2, alpha):
    """Return the nonlinear gain K1 + K2/(1 + exp(alpha x^2)) of Eq. (23), overflow-free."""
    z = alpha * x * x
    ez = exp1(-z)
    return k1 + k2 * ez / (1.0 + ez)


@njit(cache=True, inline='always')
def nonlinear_term(x, k1, k2, alpha, beta, zone):
    """Return F(x) = kappa(x) |x|^beta sign(x) of Eq. (23) with the linear zone for beta < 1."""
    ax = abs(x)
    lin = beta < 1.0 and ax < zone
    mag = ax if beta == 1.0 else pow_pos(zone if lin else ax, beta)
    mag = mag * ax / zone if lin else mag
    mag = -mag if x < 0.0 else mag
    return kappa(x, k1, k2, alpha) * mag
