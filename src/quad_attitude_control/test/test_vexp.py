"""The vectorisable exp, log and power of vexp.py against numpy."""
import numpy as np
from numba import njit

from quad_attitude_control.vexp import exp1, exp_inplace, log1, pow_pos


@njit(cache=True)
def _map(kind, x, beta):
    out = np.empty_like(x)
    for i in range(x.size):
        if kind == 0:
            out[i] = exp1(x[i])
        elif kind == 1:
            out[i] = log1(x[i])
        else:
            out[i] = pow_pos(x[i], beta[i])
    return out


def _rel(a, b):
    return np.max(np.abs(a / b - 1.0))


def test_exp_matches_numpy_and_the_array_form():
    x = np.random.default_rng(1).uniform(-700.0, 700.0, 20000)
    y = _map(0, x, x)
    assert _rel(y, np.exp(x)) < 4e-16
    z = x.copy()
    exp_inplace(z, np.empty(z.size, dtype=np.int64))
    assert _rel(y, z) < 4e-16
    edge = _map(0, np.array([0.0, -800.0, np.nan, -np.inf]), np.zeros(4))
    assert edge[0] == 1.0 and edge[1] == 0.0 and np.isnan(edge[2]) and edge[3] == 0.0


def test_log_matches_numpy_over_the_whole_range():
    rng = np.random.default_rng(2)
    x = np.concatenate([10.0 ** rng.uniform(-307.0, 307.0, 20000), rng.uniform(0.5, 2.0, 20000),
                        np.array([1e-310, 5e-324])])
    y = _map(1, x, x)
    ref = np.log(x)
    assert np.max(np.abs(y - ref) / np.maximum(np.abs(ref), 1.0)) < 4e-16
    edge = _map(1, np.array([0.0, -1.0, np.inf, np.nan, 1.0]), np.zeros(5))
    assert edge[0] == -np.inf and np.isnan(edge[1]) and edge[2] == np.inf
    assert np.isnan(edge[3]) and edge[4] == 0.0


def test_power_matches_numpy():
    rng = np.random.default_rng(3)
    x = 10.0 ** rng.uniform(-8.0, 3.0, 20000)
    beta = rng.uniform(0.05, 3.0, 20000)
    assert _rel(_map(2, x, beta), x ** beta) < 1e-14
    assert _map(2, np.array([0.0, 0.25]), np.array([0.5, 2.0])).tolist() == [0.0, 0.0625]
