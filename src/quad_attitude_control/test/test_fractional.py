"""
Fractional operators against the exact full-memory GL over 1 h, closed forms, Caputo, twins.

The oracle is written here from the GL definition (not taken from the module under test):
y_n = ts^-a sum_{k<=n} w_k x_{n-k}, regrouped over the jumps of x, and checked against the
literal sum on a prefix.
"""
import math

from numba import njit
import numpy as np
import pytest

from quad_attitude_control import variants as v
from quad_attitude_control.fractional import (derivative_step, full_gl, integral_step, K_EXACT,
                                              MS_SIZE, OP_SIZE, pack_derivative, pack_integral,
                                              tail_exponentials)
from quad_attitude_control.packing import new_memory, new_outputs, pack_params

TS = 0.02
HOUR = 180000                       # 1 h at 50 Hz
ORDERS = (0.01, 0.05, 0.5, 0.95, 1.0, 1.05, 1.5, 1.95, 1.99)


def weights(order, n):
    """GL weights w_0 .. w_{n-1} of `order`: w_k = w_{k-1} (1 - (order + 1)/k)."""
    w = np.ones(n)
    w[1:] = np.cumprod(1.0 - (order + 1.0) / np.arange(1, n))
    return w


def gl_direct(x, order):
    """Return the literal full-memory GL sum (O(n^2)); order < 0 is an integral."""
    w = weights(order, len(x))
    return np.array([np.dot(w[:n + 1], x[n::-1]) for n in range(len(x))]) * TS ** (-order)


def gl_exact(x, order):
    """Return the same sum regrouped over the jumps dx_i of x: ts^-order sum_i dx_i W_{n-i}."""
    n = len(x)
    dx = np.diff(x, prepend=0.0)
    big = weights(order - 1.0, n)       # partial sums of the weights of `order`
    y = np.zeros(n)
    for i in np.flatnonzero(dx):
        y[i:] += dx[i] * big[:n - i]
    return y * TS ** (-order)


def caputo(x, mu):
    """Return x minus what Caputo D^mu ignores: x(0), for mu > 1 also the slope (x1 - x0) k."""
    base = np.full(len(x), x[0])
    if mu > 1.0:
        base = base + (x[1] - x[0]) * np.arange(len(x))
    return x - base


@njit(cache=True)
def _run(p, x, derivative, ts):
    m = np.zeros(MS_SIZE)
    y = np.empty(len(x))
    for k in range(len(x)):
        if derivative:
            y[k] = derivative_step(p, 0, m, 0, x[k], k == 0, ts)
        else:
            y[k] = integral_step(p, 0, m, 0, x[k], ts, False)
    return y


def run_derivative(x, mu, ts=TS):
    p = np.zeros(OP_SIZE)
    pack_derivative(p, mu, ts)
    return _run(p, np.asarray(x, dtype=float), True, ts)


def run_integral(x, lam, ts=TS):
    p = np.zeros(OP_SIZE)
    pack_integral(p, lam, ts)
    return _run(p, np.asarray(x, dtype=float), False, ts)


def signals(n):
    t = np.arange(n) * TS
    return t, {'constant': np.full(n, 0.26), 'step': 0.26 * (t >= 2.0),
               'pulse': 0.26 * ((t % 10.0 >= 2.0) & (t % 10.0 < 6.0))}


def test_the_oracle_is_the_direct_sum():
    t = np.arange(3000) * TS
    pulse = 0.26 * ((t % 10.0 >= 2.0) & (t % 10.0 < 6.0))
    for x in (pulse, pulse + 0.1 * np.sin(t), np.full(3000, 0.26)):
        for order in (-1.95, -1.0, -0.5, -0.05, 0.05, 0.5, 1.0, 1.5, 1.95):
            ref = gl_direct(x, order)
            scale = np.max(np.abs(ref))
            assert np.max(np.abs(gl_exact(x, order) - ref)) <= 1e-12 * scale
            assert np.max(np.abs(full_gl(x, order, TS) - ref)) <= 1e-12 * scale


@pytest.mark.parametrize('a', [0.01, 0.05, 0.5, 0.95, 0.99])
def test_tail_weights_pointwise_up_to_a_million_samples(a):
    """Every tail weight w_k, K <= k < 2^20, within 0.1 % (the old tail: 13 % at a = 0.05)."""
    n = 2 ** 20
    w = weights(a, n)
    r, b = tail_exponentials(a)
    k = np.arange(n - K_EXACT, dtype=float)
    approx = np.zeros(n - K_EXACT)
    for rj, bj in zip(r, b):
        approx += bj * np.exp(k * math.log(rj))
    assert np.max(np.abs(approx - w[K_EXACT:]) / np.abs(w[K_EXACT:])) < 1e-3


@pytest.mark.parametrize('kind', ['I', 'D'])
@pytest.mark.parametrize('order', ORDERS)
def test_one_hour_against_full_memory_gl(kind, order):
    """
    I^lambda and D^mu of a constant, a step and the pulse stay within 0.5 % of full GL for 1 h.

    Relative error at every sample with t >= 1 s; where the exact value is 0 (before the step,
    D of a constant) ours must be exactly 0. The old tail failed this at I^0.05 (17.6 % at 1 h
    on the constant), D^0.95 (684 % on the step) and D^1.05 (13 %) among others.
    """
    t, sigs = signals(HOUR)
    for name, x in sigs.items():
        if kind == 'I':
            ours = run_integral(x, order)
            ref = gl_exact(x, -order)
        else:
            ours = run_derivative(x, order)
            ref = gl_exact(caputo(x, order), order)
        zero = ref == 0.0
        assert np.all(ours[zero] == 0.0), name
        sel = (t >= 1.0) & ~zero
        if name == 'constant' and kind == 'D':
            assert not sel.any()
            continue
        rel = np.abs(ours[sel] - ref[sel]) / np.abs(ref[sel])
        assert rel.max() < 5e-3, (name, t[sel][np.argmax(rel)], rel.max())


@pytest.mark.parametrize('order', [0.3, 0.8, 1.0, 1.2, 1.6, 1.9])
def test_dense_signal_against_full_memory_gl_30s(order):
    """A non-piecewise-constant input (pulse + sine, slope at 0): both operators, 30 s."""
    t = np.arange(1500) * TS
    x = 0.26 * ((t % 10.0 >= 2.0) & (t % 10.0 < 6.0)) + 0.1 * np.sin(t)
    ref = gl_direct(x, -order)
    assert np.max(np.abs(run_integral(x, order) - ref)) < 1e-4 * np.ptp(ref)
    ref = gl_direct(caputo(x, order), order)
    assert np.max(np.abs(run_derivative(x, order) - ref)) < 1e-4 * np.ptp(ref)


@pytest.mark.parametrize('mu', [1.05, 1.5, 1.95])
def test_caputo_ignores_the_initial_slope(mu):
    """
    Eq. 18 for mu in (1, 2): D^mu (c0 + c1 t) = 0, also after a restart in mid-signal.

    The old realisation (difference, then GL of order mu - 1) added the kick
    c1 t^(1-mu)/Gamma(2-mu) (0.5 at t = 1 s for mu = 1.5, c1 = 0.5).
    """
    t = np.arange(1501) * TS
    assert np.max(np.abs(run_derivative(0.3 + 0.5 * t, mu))) < 1e-9   # rounding of k h only
    x = np.sin(t) + 0.5 * t
    tail = run_derivative(x[700:], mu)
    ref = gl_direct(caputo(x[700:], mu), mu)
    assert np.max(np.abs(tail - ref)) < 1e-3 * np.max(np.abs(ref))   # the tail's accuracy


CLOSED_FORMS = [  # (D or I, order, x(t), exact value at t)
    ('D', 0.3, lambda t: t * t, lambda t, q: 2.0 * t ** (2.0 - q) / math.gamma(3.0 - q)),
    ('D', 0.5, lambda t: t, lambda t, q: t ** (1.0 - q) / math.gamma(2.0 - q)),
    ('D', 0.9, lambda t: t, lambda t, q: t ** (1.0 - q) / math.gamma(2.0 - q)),
    ('D', 1.05, lambda t: 1.0 + 2.0 * t + t * t,
     lambda t, q: 2.0 * t ** (2.0 - q) / math.gamma(3.0 - q)),
    ('D', 1.5, lambda t: t * t, lambda t, q: 2.0 * t ** (2.0 - q) / math.gamma(3.0 - q)),
    ('D', 1.95, lambda t: 1.0 + 2.0 * t + t * t,
     lambda t, q: 2.0 * t ** (2.0 - q) / math.gamma(3.0 - q)),
    ('I', 0.05, lambda t: 1.0 + 0.0 * t, lambda t, q: t ** q / math.gamma(1.0 + q)),
    ('I', 0.3, lambda t: 1.0 + 0.0 * t, lambda t, q: t ** q / math.gamma(1.0 + q)),
    ('I', 0.7, lambda t: 1.0 + 0.0 * t, lambda t, q: t ** q / math.gamma(1.0 + q)),
    ('I', 1.5, lambda t: 1.0 + 0.0 * t, lambda t, q: t ** q / math.gamma(1.0 + q)),
    ('I', 1.95, lambda t: 1.0 + 0.0 * t, lambda t, q: t ** q / math.gamma(1.0 + q)),
]


@pytest.mark.parametrize('kind,order,x,exact', CLOSED_FORMS)
def test_closed_forms_converge_at_first_order(kind, order, x, exact):
    """
    Pointwise error for 1 s <= t <= 30 s below 2 % at 50 Hz, halving with h.

    GL is first order; the rectangle integrator includes x_n, so I^lambda 1 is compared at
    t_n + h.

    Fails on the old D^mu, mu in (1, 2): its x'(0+) kick does not shrink with h.
    """
    errs = []
    for h in (0.02, 0.01, 0.005):
        t = np.arange(int(round(30.0 / h)) + 1) * h
        if kind == 'D':
            ours = run_derivative(x(t), order, h)
            ref = exact(t, order)
        else:
            ours = run_integral(x(t), order, h)
            ref = exact(t + h, order)
        sel = t >= 1.0 - 1e-9
        errs.append(np.max(np.abs(ours[sel] - ref[sel]) / np.abs(ref[sel])))
    assert errs[0] < 0.02
    for coarse, fine in zip(errs, errs[1:]):
        assert 0.9 < math.log2(coarse / fine) < 1.2, errs


def test_packing_equals_the_scalar_pack_bitwise():
    """Packing (vectorised over candidates) writes exactly what pack_derivative/integral do."""
    orders = np.array([1e-6, 0.01, 0.37, 0.5, 0.999, 1.0, 1.001, 1.5, 1.99, 2.0 - 1e-6])
    rows = [{'roll.mu': o, 'roll.lam': o, 'yaw.mu': 2.0 - o, 'yaw.lam': 2.0 - o} for o in orders]
    _, P = pack_params('it2_fopid', rows)
    for n, o in enumerate(orders):
        for ax, order in ((0, o), (2, 2.0 - o)):
            col = v.NG + ax * v.NA
            p = np.zeros(OP_SIZE)
            pack_derivative(p, order, TS)
            assert np.array_equal(P[n, col + v.A_OPD:col + v.A_OPD + OP_SIZE], p)
            pack_integral(p, order, TS)
            assert np.array_equal(P[n, col + v.A_OPI:col + v.A_OPI + OP_SIZE], p)


@pytest.mark.parametrize('term', ['k2', 'k3'])
def test_kernel_operators_equal_the_scalar_ones_bitwise(term):
    """
    Kernel D^mu and I^lambda equal derivative_step / integral_step bit for bit.

    The batch kernel (variants._gl_cols and its pass-3 block) against the scalar functions of
    fractional.py, on the kernel's own w sequence.

    roll.u = K3 D^mu w (or K2 I^lambda w) with K1 = 0, the other gain 0, no derivative filter
    (0 w + 0 I w is +-0, so u is K3 D^mu w exactly).
    """
    orders = [0.05, 0.7, 1.0, 1.3, 1.95]
    gain = 0.01
    rows = [{'roll.k1': 0.0, 'roll.k2': gain if term == 'k2' else 0.0,
             'roll.k3': gain if term == 'k3' else 0.0, 'roll.d_filter_hz': 0.0,
             'roll.torque_limit': 100.0, 'roll.mu': o, 'roll.lam': o} for o in orders]
    vid, P = pack_params('it2_fopid', rows)
    M = new_memory(P)
    esc, sig = new_outputs(len(rows))
    iw = v.SIGNAL_NAMES.index('roll.w')
    iu = v.SIGNAL_NAMES.index('roll.u')
    iv1 = v.SIGNAL_NAMES.index('roll.v1')
    n = 400
    ws = np.empty((n, len(rows)))
    us = np.empty((n, len(rows)))
    v1s = np.empty((n, len(rows)))
    zero = np.zeros((len(rows), 3))
    for k in range(n):
        r = zero.copy()
        r[:, 0] = 0.3 * math.sin(0.05 * k) + 0.1 * (k >= 100)
        v.law_step(vid, P, M, r, zero, zero, esc, sig)
        ws[k] = sig[:, iw]
        us[k] = sig[:, iu]
        v1s[k] = sig[:, iv1]
    for n_, o in enumerate(orders):
        p = np.zeros(OP_SIZE)
        m = np.zeros(MS_SIZE)
        if term == 'k3':
            pack_derivative(p, o, TS)
            ref = [derivative_step(p, 0, m, 0, ws[k, n_], k == 0, TS) for k in range(n)]
        else:
            pack_integral(p, o, TS)
            # the kernel's integration band holds I^lambda where |v1| >= I_BAND
            ref = [integral_step(p, 0, m, 0, ws[k, n_], TS, abs(v1s[k, n_]) >= v.I_BAND)
                   for k in range(n)]
            assert (np.abs(v1s[:, n_]) >= v.I_BAND).any()      # the band acts in this run
        assert np.array_equal(gain * np.array(ref), us[:, n_]), o
