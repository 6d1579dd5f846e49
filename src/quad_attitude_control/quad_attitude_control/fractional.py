"""
Fractional operators D^mu and I^lambda at the loop rate (Eqs. 18-19), batch-ready.

Realisation (DESIGN 4.3). Every operator is the Grunwald-Letnikov (GL) convolution
h^-a * sum_k w_k x_{n-k}, w_k = w_{k-1} (1 - (a+1)/k), of a fractional order a in [0, 1],
combined with exact integer parts:
- D^mu: mu <= 1 -> GL(a = mu) on x - x(0) (Caputo, no initial kick); mu in (1, 2) ->
  backward difference first, then GL(a = mu - 1) (D^mu = D^(mu-1) D).
- I^lambda = s^(1-lambda) (1/s): lambda <= 1 -> one rectangle integrator, then GL(a = 1 - lambda);
  lambda in (1, 2) -> two integrators, then GL(a = 2 - lambda). The product of the rectangle
  integrators and GL(a) is exactly the GL integral of order lambda, so nothing is lost at low
  frequency (a short-memory GL integral would lose most of it), and the integrator states are
  where anti-windup clamps.

The GL memory is not truncated: the first K = 8 weights are exact and the tail k >= K is a sum
of J = 16 decaying exponentials, from the exact integral w_k = -(sin(pi a)/pi) *
int_0^inf exp(-k x) exp(a x) (1 - exp(-x))^a dx sampled with the trapezoid rule on a log grid
(x from 1e-6 to 5, step 1 in ln x). Each exponential is a one-pole recursion, so a step costs
K + 2J multiply-adds whatever the history length, and the memory reaches ~1e6 samples.
Measured (test_fractional.py, benchmarks/bench_controller.py; 50 Hz, 30 s pulse signal, orders
0.1 .. 1.95): the weight tail has a relative error below 0.4 % up to k = 3000, and the outputs
differ from the exact full-memory GL by at most 0.003 % (D^mu) and 0.08 % (I^lambda) of the
output range (requirement: 1 %). Against the closed forms D^mu t^2 and I^lambda 1 the error is
the first-order GL discretisation itself (memory plays no part): at most 1 % for t >= 1 s for
orders in [0.1, 1.8], 1.8 % at order 1.95; relative to the 30 s range it is 0.03-0.3 % for
orders 0.5-1.2, 1.4 % at 1.5, 4.5 % at 0.1 and 36 % at 1.95, all of it in the first samples,
where t^0.1 and t^0.05 are nearly singular (a sampling limit at 50 Hz, not a memory one).
"""
import math

import numpy as np
from numba import njit

K_EXACT = 8
J_EXP = 16
_LOG_X = np.arange(math.log(1e-6), math.log(5.0) + 1e-9, 1.0)
assert len(_LOG_X) == J_EXP
# Packed layout of one operator: [n_int, scale h^-a, w_0..w_{K-1}, r_1..r_J, b_1..b_J].
OP_N, OP_SCALE, OP_W = 0, 1, 2
OP_R = OP_W + K_EXACT
OP_B = OP_R + J_EXP
OP_SIZE = OP_B + J_EXP
# Memory of one operator: [prev input, ring x_{n-1}..x_{n-K}, z_1..z_J, int1, int2, x0].
MS_PREV, MS_RING = 0, 1
MS_Z = MS_RING + K_EXACT
MS_INT1 = MS_Z + J_EXP
MS_INT2 = MS_INT1 + 1
MS_X0 = MS_INT2 + 1
MS_SIZE = MS_X0 + 1


def gl_weights(a, n):
    """Return the first n GL weights of order a: w_k = w_{k-1} (1 - (a + 1)/k)."""
    w = np.empty(n)
    w[0] = 1.0
    for k in range(1, n):
        w[k] = w[k - 1] * (1.0 - (a + 1.0) / k)
    return w


def tail_exponentials(a):
    """Return (r, b) with w_k ~= sum_j b_j r_j^(k-K) for k >= K (see the module docstring)."""
    x = np.exp(_LOG_X)
    c = -math.sin(math.pi * a) / math.pi
    g = np.exp(a * x) * (-np.expm1(-x)) ** a
    r = np.exp(-x)
    b = c * 1.0 * x * g * r ** K_EXACT
    return r, b


def pack_operator(out, a, n_int, ts):
    """Write one operator's coefficients into `out[:OP_SIZE]` (order a in [0, 1], ts [s])."""
    out[OP_N] = n_int
    out[OP_SCALE] = ts ** (-a)
    out[OP_W:OP_W + K_EXACT] = gl_weights(a, K_EXACT)
    r, b = tail_exponentials(a)
    out[OP_R:OP_R + J_EXP] = r
    out[OP_B:OP_B + J_EXP] = b


def pack_derivative(out, mu, ts):
    """Pack D^mu, mu in (0, 2): integer part (0 or 1 differences) and GL order."""
    n = 1 if mu > 1.0 else 0
    pack_operator(out, mu - n, n, ts)


def pack_integral(out, lam, ts):
    """Pack I^lambda, lambda in (0, 2): 1 or 2 integrators and GL order n - lambda."""
    n = 1 if lam <= 1.0 else 2
    pack_operator(out, n - lam, n, ts)


@njit(cache=True, inline='always')
def gl_step(p, o, m, s, x):
    """Advance the GL part: p = params, o = their offset, m = memory, s = its offset."""
    y = p[o + OP_W] * x
    for k in range(1, K_EXACT):
        y += p[o + OP_W + k] * m[s + MS_RING + k - 1]
    xk = m[s + MS_RING + K_EXACT - 1]
    for j in range(J_EXP):
        z = p[o + OP_R + j] * m[s + MS_Z + j] + xk
        m[s + MS_Z + j] = z
        y += p[o + OP_B + j] * z
    for k in range(K_EXACT - 1, 0, -1):
        m[s + MS_RING + k] = m[s + MS_RING + k - 1]
    m[s + MS_RING] = x
    return y * p[o + OP_SCALE]


@njit(cache=True, inline='always')
def derivative_step(p, o, m, s, x, first, ts):
    """Return D^mu x (Caputo: x(0) subtracted, first difference 0); `first` marks step 0."""
    if first:
        m[s + MS_X0] = x
        m[s + MS_PREV] = x
    if p[o + OP_N] > 0.5:
        v = (x - m[s + MS_PREV]) / ts
    else:
        v = x - m[s + MS_X0]
    m[s + MS_PREV] = x
    return gl_step(p, o, m, s, v)


@njit(cache=True, inline='always')
def integral_step(p, o, m, s, x, ts, limit, hold):
    """Return I^lambda x; integrators clamped to +-limit, frozen when `hold` (anti-windup)."""
    i1 = m[s + MS_INT1]
    i2 = m[s + MS_INT2]
    if not hold:
        i1 = min(max(i1 + ts * x, -limit), limit)
        if p[o + OP_N] > 1.5:
            i2 = min(max(i2 + ts * i1, -limit), limit)
    m[s + MS_INT1] = i1
    m[s + MS_INT2] = i2
    v = i2 if p[o + OP_N] > 1.5 else i1
    return gl_step(p, o, m, s, v)


def full_gl(x, order, ts):
    """Return the exact full-memory GL of `order` (negative = integral) of samples x."""
    x = np.asarray(x, dtype=float)
    w = gl_weights(order, len(x))
    return np.array([np.dot(w[:n + 1], x[n::-1]) for n in range(len(x))]) * ts ** (-order)
