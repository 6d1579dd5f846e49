"""
Ten minutes of repeated pulses: adaptive variants settle with leakage [I-7], drift without.

The committed tuned sets adapt little (the tuner found gamma near 0 pays on this stand), so the
drift is shown on the sets tuned on 2026-12-14 (test/data, before [I-7]; roll gamma_p 7.7),
which adapt strongly: the issue measured them reaching the projection bound in 300 s.
"""
from pathlib import Path

import pytest

from quad_attitude_control.paths import config_dir
from quad_scenarios.scenario import load_scenario
from quad_tuning import longrun
from quad_tuning.outputs import load_parameter_file

NO_LEAKAGE = {f'{a}.{k}': 0.0 for a in ('roll', 'pitch', 'yaw') for k in ('sigma_p', 'sigma_d')}


DATA = Path(__file__).resolve().parent / 'data'


def tuned(variant):
    return load_parameter_file(config_dir() / 'tuned' / f'{variant}.yaml', 'attitude_controller')


def adapting(variant):
    return load_parameter_file(DATA / f'{variant}.2026-12-14.yaml', 'attitude_controller')


def assert_settled(out):
    assert out['cycles'] == 20
    assert not out['projection_bound_reached'], out['axes']
    for axis, fig in out['axes'].items():
        for k in ('kp', 'kd'):
            drift = abs(fig[f'{k}_last_minute_drift'])
            assert drift <= 0.03 * abs(fig[f'{k}_end']) + 0.01, (axis, k, fig)
    assert out['last_vs_first'] <= 0.10, out['cycle_iae_deg_s']
    assert out['accepted']


def test_the_long_scenario_repeats_pulse():
    long, short = load_scenario('pulse_10min'), load_scenario('pulse')
    t = short.sample_times()
    assert long.n_samples == 20 * short.n_samples
    for c in (0, 7, 19):
        assert (long.setpoints(t + 30.0 * c) == short.setpoints(t)).all()
    changes = long.setpoint_changes()
    assert len(changes) == 20 * len(short.setpoint_changes())


@pytest.mark.parametrize('variant', longrun.ADAPTIVE)
def test_tuned_adaptive_gains_settle_over_ten_minutes(variant):
    assert_settled(longrun.acceptance(variant, tuned(variant)))


@pytest.mark.parametrize('mode', ['fixed', 'fuzzy'])
@pytest.mark.parametrize('variant', longrun.ADAPTIVE)
def test_strongly_adapting_gains_settle_with_the_default_leakage(variant, mode):
    assert_settled(longrun.acceptance(variant, dict(adapting(variant), lambda_mode=mode)))


@pytest.mark.parametrize('variant', longrun.ADAPTIVE)
def test_the_printed_law_drifts_and_fails_the_check(variant):
    """Zero leakage (Eqs. 21-22 as printed, fixed lambda): the check must catch the drift."""
    params = dict(adapting(variant), lambda_mode='fixed', **NO_LEAKAGE)
    out = longrun.acceptance(variant, params)
    assert not out['accepted']
    assert out['projection_bound_reached'] or out['last_vs_first'] > 0.5
