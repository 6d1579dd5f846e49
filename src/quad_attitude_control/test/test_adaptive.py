"""Adaptive scaling, Eqs. (20)-(22) with [I-6], leakage [I-7] and the fuzzy slope [I-8]."""
import math

import numpy as np
import pytest

from quad_attitude_control.adaptive import adapt_gains, fuzzy_slope
from quad_attitude_control.law import AttitudeLaw

NO_LEAK = (0.0, 0.0, 0.0)    # sigma_p, sigma_d, dead zone: the printed law


def test_gains_stay_inside_the_projection_bounds():
    rng = np.random.default_rng(7)
    kp, kd = 1.0, 1.0
    for _ in range(5000):
        e, edot = rng.normal(0, 5, 2)
        kp, kd = adapt_gains(kp, kd, e, edot, 0.02, 50.0, 50.0, 3.0, rng.choice([-1.0, 1.0]),
                             0.5, 3.0, 0.2, 2.0, *rng.uniform(0, 1, 3), 1.0, 1.0)
        assert 0.5 <= kp <= 3.0 and 0.2 <= kd <= 2.0


def test_kp_grows_while_the_error_persists():
    law = AttitudeLaw('adaptive_it2_fopid', {'roll.gamma_p': 5.0, 'roll.kp': 1.0,
                                             'roll.kp_max': 100.0})
    kps = []
    for _ in range(50):
        law.step([0.1, 0.0, 0.0], np.zeros(3), np.zeros(3))
        kps.append(law.signals()['roll.kp'][0])
    assert np.all(np.diff(kps) > 0) and kps[-1] > 1.0


def test_printed_sign_shrinks_the_gain():
    law = AttitudeLaw('adaptive_it2_fopid', {'roll.gamma_p': 5.0, 'roll.kp': 1.0,
                                             'roll.adapt_sign': -1.0})
    for _ in range(50):
        law.step([0.1, 0.0, 0.0], np.zeros(3), np.zeros(3))
    assert law.signals()['roll.kp'][0] < 1.0


def test_adaptation_lowers_the_cost_against_the_same_controller_without_it():
    """[I-6]: with the descent sign, adaptation lowers the IAE of a 15 deg step."""
    from test_law import double_integrator, tuned
    r = np.array([[0.26, 0.26, 0.0]])
    iae = {}
    for variant in ('it2_fopid', 'adaptive_it2_fopid'):
        params = tuned(**{f'{a}.{k}': v for a in ('roll', 'pitch', 'yaw')
                          for k, v in (('kp', 0.8), ('gamma_p', 5.0), ('gamma_d', 0.0))})
        hist = double_integrator(AttitudeLaw(variant, params), r)
        iae[variant] = np.abs(hist[:, 0, :2] - r[0, :2]).sum() * 0.02
    assert iae['adaptive_it2_fopid'] < 0.9 * iae['it2_fopid']


def test_printed_law_is_bit_identical_without_leakage():
    """No leakage, no dead zone: exactly kp + ts s gamma S e (the law before [I-7])."""
    rng = np.random.default_rng(3)
    for _ in range(2000):
        kp, kd, e, edot = rng.normal(0, 2, 4)
        ts, gp, gd, ls = 0.02, *rng.uniform(0, 30, 3)
        new = adapt_gains(kp, kd, e, edot, ts, gp, gd, ls, 1.0, -1e9, 1e9, -1e9, 1e9,
                          *NO_LEAK, 7.0, 7.0)
        s = edot + ls * e
        assert new == (kp + ts * 1.0 * gp * s * e, kd + ts * 1.0 * gd * s * edot)


def test_leakage_pulls_the_gains_back_to_their_initial_values():
    """[I-7]: with no error, K - K0 decays as (1 - sigma ts)^k."""
    kp, kd = 9.0, 4.0
    for _ in range(500):
        kp, kd = adapt_gains(kp, kd, 0.0, 0.0, 0.02, 10.0, 10.0, 5.0, 1.0, 0.0, 50.0, 0.0, 50.0,
                             0.5, 0.25, 0.0, 2.0, 1.0)
    assert kp - 2.0 == pytest.approx(7.0 * (1 - 0.5 * 0.02) ** 500, rel=1e-9)
    assert kd - 1.0 == pytest.approx(3.0 * (1 - 0.25 * 0.02) ** 500, rel=1e-9)


def test_dead_zone_stops_the_gradient_term_only():
    args = (0.02, 10.0, 10.0, 5.0, 1.0, 0.0, 50.0, 0.0, 50.0)
    # |S| = |0.01 + 5 * 0.01| = 0.06 < 0.1: no gradient, leakage still acts
    kp, kd = adapt_gains(3.0, 3.0, 0.01, 0.01, *args, 0.5, 0.5, 0.1, 2.0, 2.0)
    assert (kp, kd) == (3.0 - 0.02 * 0.5 * 1.0, 3.0 - 0.02 * 0.5 * 1.0)
    kp, kd = adapt_gains(3.0, 3.0, 0.1, 0.1, *args, 0.0, 0.0, 0.1, 2.0, 2.0)
    assert kp > 3.0 and kd > 3.0


def _slope_reference(z_deg, lam):
    """[I-8] from its text: Gaussian sets at 0, 7.5, 15 deg (sigma 3.75 deg), centre average."""
    mu = [math.exp(-0.5 * ((z_deg - c) / 3.75) ** 2) for c in (0.0, 7.5, 15.0)]
    return sum(m * v for m, v in zip(mu, lam)) / sum(mu)


@pytest.mark.parametrize('lam', [(12.0, 8.0, 4.0), (0.5, 20.0, 3.0), (5.0, 5.0, 5.0)])
def test_fuzzy_slope_matches_the_scalar_reference(lam):
    for z in np.linspace(0.0, 40.0, 801):     # deg; beyond ~38 deg the reference underflows
        assert fuzzy_slope(math.radians(z), *lam) == pytest.approx(_slope_reference(z, lam),
                                                                   rel=1e-12, abs=1e-12)
    # far out (yaw errors up to 180 deg) the weights never underflow together
    assert fuzzy_slope(math.pi, *lam) == pytest.approx(lam[2], rel=1e-12)


def test_kernel_lambda_is_the_low_passed_fuzzy_slope():
    """The law's lambda(t) = first-order low-pass (tau) of the reference, starting at it."""
    lam = {'roll.lambda_small': 14.0, 'roll.lambda_medium': 6.0, 'roll.lambda_large': 2.0,
           'roll.lambda_tau_s': 0.2}
    law = AttitudeLaw('adaptive_it2_fopid', lam)
    rng = np.random.default_rng(5)
    c = 1.0 - math.exp(-0.02 / 0.2)
    state = None
    for k in range(300):
        e = math.radians(20.0 * math.sin(k / 25.0)) + rng.normal(0, 0.01)
        law.step([e, 0.0, 0.0], np.zeros(3), np.zeros(3))
        raw = _slope_reference(abs(math.degrees(e)), (14.0, 6.0, 2.0))
        state = raw if state is None else state + c * (raw - state)
        assert law.signals()['roll.lam'][0] == pytest.approx(state, rel=1e-10)


def test_fixed_mode_uses_lambda_s_and_fuzzy_mode_changes_the_adaptation():
    base = {'roll.gamma_p': 5.0, 'roll.lambda_s': 3.0}
    kps = {}
    for mode in ('fixed', 'fuzzy'):
        law = AttitudeLaw('adaptive_it2_fopid', dict(base, lambda_mode=mode))
        for _ in range(20):
            law.step([0.05, 0.0, 0.0], np.zeros(3), np.array([0.1, 0.0, 0.0]))
        kps[mode] = law.signals()['roll.kp'][0]
        if mode == 'fixed':
            assert law.signals()['roll.lam'][0] == 3.0
    assert kps['fixed'] != kps['fuzzy']
