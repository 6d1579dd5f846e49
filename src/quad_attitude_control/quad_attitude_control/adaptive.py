"""
Adaptive input scaling of the IT2 controller, Eqs. (20)-(22) with [I-6].

S = edot + lambda_s e (Eq. 20). The printed law dKp/dt = -gamma_P S e, dKd/dt = -gamma_D S edot
shrinks the gains while an error persists whatever the sign convention of e, so (DESIGN [I-6])
the gradient descent on 1/2 S^2 for a plant of positive gain under negative feedback is
implemented: dKp/dt = s gamma_P S e, dKd/dt = s gamma_D S edot with s = adapt_sign (+1 default,
-1 gives the printed law). Forward Euler at the loop rate, then projection onto
[kp_min, kp_max] x [kd_min, kd_max].
"""
from numba import njit


@njit(cache=True, inline='always')
def adapt_gains(kp, kd, e, edot, ts, gamma_p, gamma_d, lambda_s, sign,
                kp_min, kp_max, kd_min, kd_max):
    """Return the next (Kp, Kd) of Eqs. (20)-(22) [I-6], projected onto their bounds."""
    s = edot + lambda_s * e
    kp = kp + ts * sign * gamma_p * s * e
    kd = kd + ts * sign * gamma_d * s * edot
    kp = min(max(kp, kp_min), kp_max)
    kd = min(max(kd, kd_min), kd_max)
    return kp, kd
