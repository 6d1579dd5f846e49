"""
Adaptive input scaling of the IT2 controller, Eqs. (20)-(22) with [I-6], [I-7] and [I-8].

S = edot + lambda e (Eq. 20). The printed law dKp/dt = -gamma_P S e, dKd/dt = -gamma_D S edot
shrinks the gains while an error persists whatever the sign convention of e, so (DESIGN [I-6])
the gradient descent on 1/2 S^2 for a plant of positive gain under negative feedback is
implemented: dKp/dt = s gamma_P S e, dKd/dt = s gamma_D S edot with s = adapt_sign (+1 default,
-1 gives the printed law).

[I-7] sigma-modification: S e and S edot contain lambda e^2 and edot^2, which never change sign
(and edot^2 carries the sensor noise), so the printed law drifts until the projection bound.
A leakage towards the initial gains restores them:
    dKp/dt = s gamma_P S e [|S| >= s0] - sigma_P (Kp - Kp0),
    dKd/dt = s gamma_D S edot [|S| >= s0] - sigma_D (Kd - Kd0),
with Kp0, Kd0 the configured initial values and s0 an optional dead zone on |S| (0 = off) in
which the gradient term stops (the leakage keeps acting). sigma = 0, s0 = 0 is the printed law
(bit for bit). Forward Euler at the loop rate, then projection onto [kp_min, kp_max] x
[kd_min, kd_max].

[I-8] The slope lambda of S is adapted by a type-1 fuzzy system on z = |e| (singleton
fuzzifier, product inference, centre-average defuzzifier): three Gaussian sets with centres
0, 7.5 and 15 deg and sigma 3.75 deg, singleton consequents lambda_small, lambda_medium,
lambda_large, lambda(z) = sum mu_j(z) lambda_j / sum mu_j(z); the kernel low-passes it with
time constant lambda_tau_s. The exponents are shifted by their maximum before exp, so the
weights never underflow together (for |e| far beyond 15 deg lambda -> lambda_large).
"""
import math

from numba import njit

from .vexp import exp1

LAMBDA_CENTERS_RAD = (0.0, math.radians(7.5), math.radians(15.0))
LAMBDA_SIGMA_RAD = math.radians(3.75)
_Q = 0.5 / LAMBDA_SIGMA_RAD ** 2
_C1, _C2 = LAMBDA_CENTERS_RAD[1], LAMBDA_CENTERS_RAD[2]


@njit(cache=True, inline='always')
def adapt_gains(kp, kd, e, edot, ts, gamma_p, gamma_d, lambda_s, sign,
                kp_min, kp_max, kd_min, kd_max, sigma_p, sigma_d, deadzone, kp0, kd0):
    """Return the next (Kp, Kd) of Eqs. (20)-(22) [I-6] with leakage [I-7], projected."""
    s = edot + lambda_s * e
    g = 1.0 if abs(s) >= deadzone else 0.0
    kp_next = kp + ts * sign * gamma_p * s * e * g - ts * sigma_p * (kp - kp0)
    kd_next = kd + ts * sign * gamma_d * s * edot * g - ts * sigma_d * (kd - kd0)
    kp_next = min(max(kp_next, kp_min), kp_max)
    kd_next = min(max(kd_next, kd_min), kd_max)
    return kp_next, kd_next


@njit(cache=True, inline='always')
def fuzzy_slope(z, lam_small, lam_medium, lam_large):
    """Return lambda(z) of [I-8] for z = |e| [rad] (centre average of three singletons)."""
    a0 = -_Q * z * z
    d1 = z - _C1
    a1 = -_Q * d1 * d1
    d2 = z - _C2
    a2 = -_Q * d2 * d2
    m = max(a0, max(a1, a2))
    w0 = exp1(a0 - m)
    w1 = exp1(a1 - m)
    w2 = exp1(a2 - m)
    return (w0 * lam_small + w1 * lam_medium + w2 * lam_large) / (w0 + w1 + w2)
