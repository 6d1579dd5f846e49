"""
Fractional operators D^mu and I^lambda at the loop rate (Eqs. 18-19), batch-ready.

Realisation (DESIGN 4.3). Every operator is the Grunwald-Letnikov (GL) convolution
h^-a * sum_k w_k u_{n-k}, w_k = w_{k-1} (1 - (a+1)/k), of a fractional order a in [0, 1],
combined with exact integer parts:
- D^mu (Caputo, Eq. 18): mu <= 1 -> GL(a = mu) of x - x(0); mu in (1, 2) -> backward
  difference v = (x_n - x_{n-1})/h first (v_0 = 0), then GL(a = mu - 1) of v - v_1, v_1 being
  the first difference after the start, the discrete x'(0+). Eq. 18 with a = 2 is
  I^(2-mu) x'', which ignores both x(0) and x'(0+); GL of v alone (what this module did before)
  is the Riemann-Liouville D^(mu-1) of x', which adds x'(0+) t^(1-mu)/Gamma(2-mu) after every
  start or variant switch (D^1.5 of 1 + 2t + t^2: +50 % of the value at t = 1 s). The price:
  the baseline is one sample of a first difference, so the noise on that sample stays in the
  output as a decaying step response of GL(mu - 1), as the kick did. In terms of x: D^mu is
  exactly the full GL of order mu of x - x_0 - (x_1 - x_0) n (caputo_input), so D^mu of a
  ramp is 0.
- I^lambda = s^(1-lambda) (1/s): lambda <= 1 -> one rectangle integrator, then GL(a = 1 - lambda);
  lambda in (1, 2) -> two integrators, then GL(a = 2 - lambda). The product of the rectangle
  integrators and GL(a) is exactly the GL integral of order lambda, so nothing is lost at low
  frequency (a short-memory GL integral would lose most of it). The integrator states are where
  the anti-windup acts: they are frozen while the actuators saturate in the direction of x
  (conditional integration, variants.py), never clamped: I^lambda x = c needs the integrator
  state I^(1-lambda) c = c t^(1-lambda) / Gamma(2 - lambda) (lambda < 1; two integrators:
  c t^(2-lambda) / Gamma(3 - lambda)), which grows without bound, so a clamp on it is reached
  by any constant load and then lets the integral action fade (issue 22: roll lambda = 0.16
  reached a clamp of 10 after 4.5 min of a 0.05 N m torque).

Memory. The first K = 8 weights are exact; the tail k >= K is a sum of J = 24 decaying
exponentials b_j r_j^(k-K) from the exact integral w_k = -(sin(pi a)/pi) *
int_0^inf exp(-k x) exp(a x) (1 - exp(-x))^a dx, trapezoid rule in ln x with step ETA = 0.8 on
the nodes x_j = 3 e^(-0.8 j) (3 .. 3.1e-8; r_j = exp(-x_j) does not depend on the order, so it
is a constant of the kernel, not a packed parameter), the geometric rest of the grid below
x_23 folded into the last node, and all b_j rescaled by one factor so that the tail weights
K .. HORIZON = 2^20 sum to the exact S_HORIZON - S_{K-1} (S_n = sum_{k<=n} w_k =
Gamma(n+1-a)/(Gamma(1-a) Gamma(n+1)); partial_sums). That conservation is what keeps long
runs exact: I^lambda of a constant is h^(1-a) sum_k w_k (n+1-k), a small difference of large
terms, so any error in the tail's sum grows like n (the earlier tail, step 1 in ln x, 16 nodes
from 1e-6, no conservation, drifted on I^0.05 of a constant by 0.19 % at 30 s, 1.66 % at
5 min, 9.1 % at 30 min and 17.6 % at 1 h, and its D^0.95 of a step was off by 351 % at 1 h).
Each exponential is a one-pole recursion, so a step costs K + 2J multiply-adds whatever the
history length.

Error vs time (benchmarks/bench_controller.py and test_fractional.py; 50 Hz; orders 0.01,
0.05, 0.3, 0.5, 0.7, 0.95, 1, 1.05, 1.3, 1.5, 1.7, 1.95, 1.99; inputs constant, step, pulse;
relative to the exact full-memory GL at every sample t >= 1 s, worst case):

    window            D^mu       I^lambda
    1 s - 30 s        0.071 %    0.0055 %
    30 s - 5 min      0.067 %    0.0054 %
    5 min - 30 min    0.066 %    0.0048 %
    30 min - 1 h      0.066 %    0.0046 %    (the requirement, DESIGN 10: 0.5 %)
    1 h - 3 h         0.052 %    0.0023 %    (constant and step only from here)
    3 h - 6 h         0.051 %    0.0022 %
    6 h - 10 h        0.10 %     0.0021 %

The errors are the trapezoid rule's ripple in ln k (every tail weight within 5.3e-4 of w_k up
to k = 2^20, test_fractional.py), and they do not grow with time until n passes HORIZON, where
the conservation and the lowest node stop covering the tail (the 6 h - 10 h row: n = 1.1e6 ..
1.8e6). The bound is in samples: at a loop rate f it holds for
2^20 / f seconds (5.8 h at 50 Hz, 35 min at 500 Hz). The worst cases are D^mu near 2 on the
pulse (the weights themselves, summed over the pulse's edges).

Against closed forms (D^mu t^2 = 2 t^(2-mu)/Gamma(3-mu), I^lambda 1 = t^lambda/Gamma(1+lambda))
the error is the first-order GL discretisation itself, O(h/t): at most 1.95 % for t >= 1 s at
50 Hz (D^1.05, where the Caputo baseline v_1 is the slope at h/2, not at 0), halving with
every halving of h (observed order 0.93-1.11 over h = 0.02 .. 0.0025 s). Memory plays no part
in it.
"""
import math

import numpy as np
from numba import njit

K_EXACT = 8
J_EXP = 24
ETA = 0.8
X_MAX = 3.0
HORIZON = 2 ** 20
# Tail nodes x_j = X_MAX exp(-ETA j), j = 0 .. J-1 (x_23 = 3.1e-8), and their poles r_j.
_LOG_X = math.log(X_MAX) - ETA * np.arange(J_EXP)
X_NODES = np.exp(_LOG_X)
R_NODES = np.exp(-X_NODES)
# Packed layout of one operator: [n_int, scale h^-a, w_0..w_{K-1}, b_1..b_J].
OP_N, OP_SCALE, OP_W = 0, 1, 2
OP_B = OP_W + K_EXACT
OP_SIZE = OP_B + J_EXP
# Memory of one operator: [prev input, ring x_{n-1}..x_{n-K}, z_1..z_J, int1, int2, baseline,
# number of baseline samples taken].
MS_PREV, MS_RING = 0, 1
MS_Z = MS_RING + K_EXACT
MS_INT1 = MS_Z + J_EXP
MS_INT2 = MS_INT1 + 1
MS_X0 = MS_INT2 + 1
MS_NBASE = MS_X0 + 1
MS_SIZE = MS_NBASE + 1


def gl_weights(a, n):
    """Return the first n GL weights of order a: w_k = w_{k-1} (1 - (a + 1)/k)."""
    w = np.ones(n)
    if n > 1:
        w[1:] = np.cumprod(1.0 - (a + 1.0) / np.arange(1, n))
    return w


def head_weights(a):
    """Return the exact weights w_0 .. w_{K-1} of the orders a [N] as an [N, K] array."""
    a = np.asarray(a, dtype=float)
    w = np.empty(a.shape + (K_EXACT,))
    w[..., 0] = 1.0
    for k in range(1, K_EXACT):
        w[..., k] = w[..., k - 1] * (1.0 - (a + 1.0) / k)
    return w


def _log_gamma_ratio(z, a):
    """Return ln Gamma(z - a) - ln Gamma(z), z >= 8, a in [0, 1] (Stirling, error < 3e-11)."""
    def s(v):
        return (1.0 / (12.0 * v) - 1.0 / (360.0 * v ** 3) + 1.0 / (1260.0 * v ** 5)
                - 1.0 / (1680.0 * v ** 7))
    return (z - a - 0.5) * np.log1p(-a / z) - a * math.log(z) + a + s(z - a) - s(z)


def partial_sums(a):
    """
    Return (S_{K-1}, S_HORIZON) of the orders a [N]: S_n = sum_{k<=n} w_k = prod (1 - a/k).

    S_{K-1} is the product; S_HORIZON = S_{K-1} Gamma(H + 1 - a) Gamma(K) / (Gamma(H + 1)
    Gamma(K - a)) from Stirling's series (S_n = Gamma(n + 1 - a) / (Gamma(1 - a) Gamma(n + 1))).
    """
    a = np.asarray(a, dtype=float)
    s_head = np.ones_like(a)
    for k in range(1, K_EXACT):
        s_head = s_head * (1.0 - a / k)
    ratio = np.exp(_log_gamma_ratio(HORIZON + 1.0, a) - _log_gamma_ratio(float(K_EXACT), a))
    return s_head, s_head * ratio


# Per node: ETA x_j r_j^K, ln g_j / a = x_j + ln(1 - r_j) (see tail_coefficients) and the
# sum of r_j^(k-K) over k = K .. HORIZON. Powers are written as exp(a ln) on purpose: numpy's
# `**` takes a sqrt shortcut for a one-element exponent 0.5, so pack_operator (one order) and
# packing (N orders) would differ in the last bit.
_B_NODE = ETA * X_NODES * np.exp(-K_EXACT * X_NODES)
_LOG_G = X_NODES + np.log(-np.expm1(-X_NODES))
_R_SUM = np.expm1(-(HORIZON - K_EXACT + 1) * X_NODES) / np.expm1(-X_NODES)


def tail_coefficients(a):
    """
    Return b [N, J] with w_k ~= sum_j b_j r_j^(k-K) for k >= K, for the orders a [N] in [0, 1].

    Trapezoid rule of the integral in the module docstring on the log grid X_NODES, the nodes
    below the grid folded into the last one, the whole rescaled so that the tail weights
    K .. HORIZON sum to the exact S_HORIZON - S_{K-1}.
    """
    a = np.asarray(a, dtype=float)[..., None]
    c = -np.sin(math.pi * a) / math.pi
    b = c * _B_NODE * np.exp(a * _LOG_G)
    b[..., -1] = b[..., -1] / -np.expm1(-(1.0 + a[..., 0]) * ETA)
    approx = np.sum(b * _R_SUM, axis=-1)     # one row at a time: the same sum for any N
    s_head, s_h = partial_sums(a[..., 0])
    exact = s_h - s_head
    scale = np.divide(exact, approx, out=np.ones_like(approx), where=approx != 0.0)
    return b * scale[..., None]


def tail_exponentials(a):
    """Return (r, b) with w_k ~= sum_j b_j r_j^(k-K) for k >= K (one order a in [0, 1])."""
    return R_NODES.copy(), tail_coefficients(np.array([float(a)]))[0]


def pack_operators(out, a, n_int, ts):
    """Write N operators into the rows of out [N, >= OP_SIZE]: orders a, n_int, ts [N] arrays."""
    a = np.asarray(a, dtype=float)
    if not np.all((a >= 0.0) & (a <= 1.0)):
        bad = a[~((a >= 0.0) & (a <= 1.0))]
        raise ValueError(f'GL order must be in [0, 1] (mu, lambda in (0, 2)); got {bad[:5]}')
    out[:, OP_N] = n_int
    out[:, OP_SCALE] = np.exp(-a * np.log(np.asarray(ts, dtype=float)))
    out[:, OP_W:OP_W + K_EXACT] = head_weights(a)
    out[:, OP_B:OP_B + J_EXP] = tail_coefficients(a)


def pack_operator(out, a, n_int, ts):
    """Write one operator's coefficients into `out[:OP_SIZE]` (order a in [0, 1], ts [s])."""
    pack_operators(out[np.newaxis, :OP_SIZE], np.array([float(a)]), float(n_int),
                   np.array([float(ts)]))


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
        z = R_NODES[j] * m[s + MS_Z + j] + xk
        m[s + MS_Z + j] = z
        y += p[o + OP_B + j] * z
    for k in range(K_EXACT - 1, 0, -1):
        m[s + MS_RING + k] = m[s + MS_RING + k - 1]
    m[s + MS_RING] = x
    return y * p[o + OP_SCALE]


@njit(cache=True, inline='always')
def derivative_step(p, o, m, s, x, first, ts):
    """
    Return D^mu x (Caputo, Eq. 18); `first` marks step 0 (a start or a switch).

    The GL part sees v - v_base, v = x (mu <= 1) or (x - x_prev)/ts (mu > 1, first difference
    0), v_base = v at sample n_int after the restart: x(0), or the first difference, the
    discrete x'(0+).
    """
    if first:
        m[s + MS_PREV] = x
        m[s + MS_NBASE] = 0.0
    if p[o + OP_N] > 0.5:
        v = (x - m[s + MS_PREV]) / ts
    else:
        v = x
    m[s + MS_PREV] = x
    if m[s + MS_NBASE] <= p[o + OP_N]:
        m[s + MS_X0] = v
        m[s + MS_NBASE] += 1.0
    return gl_step(p, o, m, s, v - m[s + MS_X0])


@njit(cache=True, inline='always')
def integral_step(p, o, m, s, x, ts, hold):
    """
    Return I^lambda x; the integrators are frozen when `hold` (conditional integration).

    The integrator states are not clamped: holding a constant I^lambda x needs them to grow
    like t^(1 - lambda) for ever (module docstring), so any clamp is reached by any constant
    load. The caller's `hold` is the anti-windup against the actuator limits (variants.py).
    """
    i1 = m[s + MS_INT1]
    i2 = m[s + MS_INT2]
    if not hold:
        i1 = i1 + ts * x
        if p[o + OP_N] > 1.5:
            i2 = i2 + ts * i1
    m[s + MS_INT1] = i1
    m[s + MS_INT2] = i2
    v = i2 if p[o + OP_N] > 1.5 else i1
    return gl_step(p, o, m, s, v)


def full_gl(x, order, ts):
    """
    Return the exact full-memory GL of `order` (negative = integral) of the samples x.

    y_n = ts^-order sum_{k<=n} w_k x_{n-k}, computed as ts^-order sum_i dx_i W_{n-i} with the
    jumps dx_i = x_i - x_{i-1} (x_{-1} = 0) and W the weights of order - 1 (the partial sums
    of w): the same sum regrouped, exact to rounding, and fast for piecewise-constant inputs
    (a 1 h pulse has 720 jumps). Dense inputs go through numpy's direct convolution.
    """
    x = np.asarray(x, dtype=float)
    n = len(x)
    dx = np.diff(x, prepend=0.0)
    big = gl_weights(order - 1.0, n)
    jumps = np.flatnonzero(dx)
    if len(jumps) > n // 64:
        return np.convolve(dx, big)[:n] * ts ** (-order)
    y = np.zeros(n)
    for i in jumps:
        y[i:] += dx[i] * big[:n - i]
    return y * ts ** (-order)


def caputo_input(x, mu):
    """Return x minus its discrete Taylor part at 0 that D^mu subtracts (Eq. 18, see above)."""
    x = np.asarray(x, dtype=float)
    base = np.full(len(x), x[0])
    if mu > 1.0 and len(x) > 1:
        base += (x[1] - x[0]) * np.arange(len(x))
    return x - base
