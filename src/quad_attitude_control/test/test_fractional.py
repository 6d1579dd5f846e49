"""Fractional operators: closed forms and the exact full-memory GL over a 30 s pulse."""
import math

import numpy as np
import pytest

from quad_attitude_control.fractional import (derivative_step, full_gl, gl_weights,
                                              integral_step, K_EXACT, MS_SIZE, OP_SIZE,
                                              pack_derivative, pack_integral,
                                              tail_exponentials)

TS = 0.02


def run_derivative(x, mu):
    p = np.zeros(OP_SIZE)
    pack_derivative(p, mu, TS)
    m = np.zeros(MS_SIZE)
    return np.array([derivative_step(p, 0, m, 0, xv, k == 0, TS) for k, xv in enumerate(x)])


def run_integral(x, lam):
    p = np.zeros(OP_SIZE)
    pack_integral(p, lam, TS)
    m = np.zeros(MS_SIZE)
    return np.array([integral_step(p, 0, m, 0, xv, TS, 1e12, False) for xv in x])


def pulse(n):
    t = np.arange(n) * TS
    return 0.26 * ((t % 10.0 >= 2.0) & (t % 10.0 < 6.0))


@pytest.mark.parametrize('a', [0.05, 0.2, 0.5, 0.8, 0.95])
def test_tail_weights(a):
    w = gl_weights(a, 3000)
    r, b = tail_exponentials(a)
    k = np.arange(K_EXACT, 3000)
    approx = (b[None, :] * r[None, :] ** (k[:, None] - K_EXACT)).sum(1)
    assert np.max(np.abs(approx - w[K_EXACT:]) / np.abs(w[K_EXACT:])) < 4e-3


@pytest.mark.parametrize('lam', [0.3, 0.7, 0.9, 1.0, 1.3, 1.8])
def test_integral_vs_full_memory_gl_on_30s_pulse(lam):
    x = pulse(1500)
    ours = run_integral(x, lam)
    ref = full_gl(x, -lam, TS)
    assert np.max(np.abs(ours - ref)) < 5e-4 * np.ptp(ref)


@pytest.mark.parametrize('mu', [0.3, 0.8, 1.0, 1.2, 1.9])
def test_derivative_vs_full_memory_gl_on_30s_pulse(mu):
    x = pulse(1500) + 0.1 * np.sin(np.arange(1500) * TS)
    ours = run_derivative(x, mu)
    if mu > 1:
        dx = np.diff(x, prepend=x[0]) / TS
        ref = full_gl(dx, mu - 1, TS)
    else:
        ref = full_gl(x - x[0], mu, TS)
    assert np.max(np.abs(ours - ref)) < 5e-4 * np.ptp(ref)


@pytest.mark.parametrize('mu,p', [(0.5, 1.0), (0.3, 2.0), (1.5, 2.0), (0.9, 1.0)])
def test_derivative_closed_form(mu, p):
    t = np.arange(0, 1501) * TS
    ours = run_derivative(t ** p, mu)
    exact = math.gamma(p + 1) / math.gamma(p + 1 - mu) * t ** (p - mu)
    sel = t >= 1.0
    assert np.max(np.abs(ours[sel] - exact[sel]) / np.abs(exact[sel])) < 0.01


@pytest.mark.parametrize('lam', [0.3, 0.7, 1.0, 1.5])
def test_integral_of_one_closed_form(lam):
    t = np.arange(1, 1501) * TS
    ours = run_integral(np.ones(1500), lam)
    exact = t ** lam / math.gamma(lam + 1)
    sel = t >= 1.0
    assert np.max(np.abs(ours[sel] - exact[sel]) / exact[sel]) < 0.01
