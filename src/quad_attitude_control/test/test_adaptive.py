"""Adaptive scaling, Eqs. (20)-(22) with [I-6]: projection and growth while an error persists."""
import numpy as np

from quad_attitude_control.adaptive import adapt_gains
from quad_attitude_control.law import AttitudeLaw


def test_gains_stay_inside_the_projection_bounds():
    rng = np.random.default_rng(7)
    kp, kd = 1.0, 1.0
    for _ in range(5000):
        e, edot = rng.normal(0, 5, 2)
        kp, kd = adapt_gains(kp, kd, e, edot, 0.02, 50.0, 50.0, 3.0, rng.choice([-1.0, 1.0]),
                             0.5, 3.0, 0.2, 2.0)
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
