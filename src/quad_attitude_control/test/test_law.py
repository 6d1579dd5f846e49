"""The five variants through AttitudeLaw: closed loops, batch = N single runs, safety."""
import math

import numpy as np
import pytest

from quad_attitude_control.law import AttitudeLaw
from quad_attitude_control.params import VARIANTS

SYMMETRIC = {}
for _axis in ('roll', 'pitch', 'yaw'):
    for _v in ('v1', 'v2'):
        SYMMETRIC[f'{_axis}.mf_{_v}_centers'] = list(np.linspace(-1, 1, 7))
        SYMMETRIC[f'{_axis}.mf_{_v}_sigma_upper'] = [0.2] * 7
        SYMMETRIC[f'{_axis}.mf_{_v}_sigma_lower'] = [0.1] * 7

# Gains that make u ~ 0.6 e + 0.15 edot [N m] on the double integrator below.
FUZZY_GAINS = {'kp': 2.0, 'kd': 0.5, 'k1': 0.3, 'k2': 0.05, 'k3': 0.0, 'mu': 0.5, 'lam': 0.9,
               'k11': 0.25, 'k12': 0.1, 'alpha1': 1.0, 'beta1': 1.0,
               'k21': 0.05, 'k22': 0.0, 'alpha2': 1.0, 'beta2': 1.0,
               'k31': 0.0, 'k32': 0.0, 'alpha3': 1.0, 'beta3': 1.0,
               'gamma_p': 1.0, 'gamma_d': 0.1, 'lambda_s': 5.0, 'kp_max': 4.0, 'kd_max': 1.0}
INERTIA = np.array([0.007, 0.007, 0.012])


def tuned(**extra):
    """Return symmetric MFs + FUZZY_GAINS on every axis, plus `extra` overrides."""
    params = dict(SYMMETRIC)
    for axis in ('roll', 'pitch', 'yaw'):
        params.update({f'{axis}.{k}': v for k, v in FUZZY_GAINS.items()})
    params.update(extra)
    return params


def double_integrator(law, r, seconds=6.0):
    """Close the loop on I theta'' = u (torque from the law's signals); return angle history."""
    ts = 1.0 / 50.0
    th, om = np.zeros((law.size, 3)), np.zeros((law.size, 3))
    out = []
    for _ in range(int(seconds / ts)):
        law.step(r, th, om)
        sig = law.signals()
        u = np.stack([sig[f'{a}.u'] for a in ('roll', 'pitch', 'yaw')], axis=1)
        acc = u / INERTIA
        th = th + ts * om + 0.5 * ts * ts * acc
        om = om + ts * acc
        out.append(th.copy())
    return np.array(out)


@pytest.mark.parametrize('variant', VARIANTS)
def test_each_variant_tracks_a_step_on_a_double_integrator(variant):
    law = AttitudeLaw(variant, tuned())
    r = np.array([[0.2, -0.15, 0.1]])
    hist = double_integrator(law, r)
    assert np.all(np.abs(hist[-50:, 0, :] - r[0]) < 0.01), hist[-1]
    assert np.all(np.isfinite(hist))


@pytest.mark.parametrize('variant', VARIANTS)
def test_batch_of_n_equals_n_runs_of_one(variant):
    rng = np.random.default_rng(5)
    rows = []
    for n in range(6):
        p = tuned()
        for axis in ('roll', 'pitch', 'yaw'):
            for k in ('kp', 'kd', 'k1', 'k2', 'k3', 'pid_kp', 'pid_kd', 'gamma_p'):
                p[f'{axis}.{k}'] = p.get(f'{axis}.{k}', 0.1) * rng.uniform(0.5, 1.5) + 0.01
            p[f'{axis}.mu'] = rng.uniform(0.2, 1.8)
            p[f'{axis}.lam'] = rng.uniform(0.2, 1.8)
        rows.append(p)
    inputs = rng.normal(0, 0.3, (40, 3, 6, 3))
    batch = AttitudeLaw(variant, rows)
    singles = [AttitudeLaw(variant, row) for row in rows]
    for k in range(40):
        esc = batch.step(*inputs[k]).copy()
        for n, law in enumerate(singles):
            one = law.step(*(x[n:n + 1] for x in inputs[k]))
            assert np.array_equal(one[0], esc[n])


@pytest.mark.parametrize('variant', VARIANTS)
def test_zero_input_gives_zero_torque_and_hover(variant):
    law = AttitudeLaw(variant, tuned())
    for _ in range(100):
        esc = law.step(np.zeros(3), np.zeros(3), np.zeros(3))
    sig = law.signals()
    for axis in ('roll', 'pitch', 'yaw'):
        assert abs(sig[f'{axis}.u'][0]) < 1e-12
    assert np.ptp(esc) < 1e-6 and 1400 < esc[0, 0] < 1700


@pytest.mark.parametrize('variant', VARIANTS)
def test_no_nan_on_corner_cases(variant):
    law = AttitudeLaw(variant, tuned())
    for big in (1e3, -1e6, 1e12, 0.0):
        for _ in range(20):
            esc = law.step([big, -big, big], [0.0, big, -big], [big, 0.0, -big])
            assert np.all(np.isfinite(esc))
            assert np.all((esc >= 1000.0) & (esc <= 2000.0))
            assert all(np.all(np.isfinite(v)) for v in law.signals().values())


@pytest.mark.parametrize('variant', VARIANTS)
def test_non_finite_input_gives_the_stop_command(variant):
    law = AttitudeLaw(variant, tuned())
    law.step(np.zeros(3), np.zeros(3), np.zeros(3))
    for bad in (math.nan, math.inf, -math.inf):
        esc = law.step([0.0, bad, 0.0], np.zeros(3), np.zeros(3))
        assert np.all(esc == 1000.0)
        assert law.signals()['failsafe'][0] == 1.0
    esc = law.step(np.zeros(3), np.zeros(3), np.zeros(3))
    assert law.signals()['failsafe'][0] == 0.0 and np.all(esc > 1400)


@pytest.mark.parametrize('new', ['adaptive_it2_nl_fopid', 'it2_fopid'])
def test_variant_switch_is_bumpless(new):
    def run(tau):
        law = AttitudeLaw('pid', tuned(bumpless_tau_s=tau))
        th, om = np.zeros(3), np.zeros(3)
        out = []
        for k in range(200):
            if k == 100:
                law.set_variant(new)
            out.append(law.step([0.2, -0.1, 0.05], th, om).copy()[0])
            u = np.array([law.signals()[f'{a}.u'][0] for a in ('roll', 'pitch', 'yaw')])
            acc = u / INERTIA
            th, om = th + 0.02 * om + 2e-4 * acc, om + 0.02 * acc
        return np.max(np.abs(np.diff(out, axis=0)), axis=1)
    steps, abrupt = run(0.3), run(0.0)
    # steps[99] is the step into the first sample of the new variant.
    assert steps[99] <= steps[100] + 1e-9
    assert steps[99] < 0.1 * abrupt[99]
    assert np.max(steps[150:]) < 5.0


def test_bad_parameters_are_rejected():
    for bad, word in (({'roll.kp': -1.0}, 'negative'), ({'pitch.mu': 2.5}, '(0, 2)'),
                      ({'yaw.k1': math.nan}, 'finite'), ({'roll.lam': 0.0}, '(0, 2)')):
        with pytest.raises(ValueError, match=word.replace('(', r'\(').replace(')', r'\)')):
            AttitudeLaw('pid', bad)
    with pytest.raises(ValueError, match='Unknown variant'):
        AttitudeLaw('lqr')
