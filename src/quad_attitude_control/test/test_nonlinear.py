"""Nonlinear gain of Eq. (23): bounds, continuity at the linear zone, no overflow."""
import numpy as np

from quad_attitude_control.nonlinear import kappa, nonlinear_term


def test_gain_stays_in_its_bounds():
    rng = np.random.default_rng(6)
    for _ in range(2000):
        k1, k2, alpha = rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(0, 50)
        x = rng.normal(0, 10) * rng.choice([1e-6, 1.0, 1e3])
        g = kappa(x, k1, k2, alpha)
        assert k1 - 1e-12 <= g <= k1 + k2 / 2 + 1e-12
    assert kappa(0.0, 1.0, 2.0, 3.0) == 2.0
    assert kappa(1e200, 1.0, 2.0, 3.0) == 1.0


def test_linear_zone_is_continuous_and_odd():
    zone = 1e-3
    for beta in (0.2, 0.5, 0.9):
        inside = nonlinear_term(zone * (1 - 1e-12), 1.0, 0.0, 0.0, beta, zone)
        outside = nonlinear_term(zone * (1 + 1e-12), 1.0, 0.0, 0.0, beta, zone)
        assert abs(inside - outside) < 1e-9
        assert nonlinear_term(-0.3, 1.0, 0.5, 2.0, beta, zone) == -nonlinear_term(
            0.3, 1.0, 0.5, 2.0, beta, zone)
    assert nonlinear_term(0.0, 1.0, 1.0, 1.0, 0.5, zone) == 0.0
    assert nonlinear_term(0.25, 2.0, 0.0, 1.0, 2.0, zone) == 2.0 * 0.0625
