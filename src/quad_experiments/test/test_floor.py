"""
The floor (quad_experiments.floor): scored as the controllers are, no preview, below every variant.

GIVEN a controller's noise-free ESC record WHEN replayed open loop THEN its cost is the tuner's
cost of that controller bit for bit. GIVEN two scenarios equal up to a setpoint change WHEN the
floor is planned THEN the commands before the change are identical (no preview). GIVEN the
committed gains THEN the floor of `pulse` is below every variant on every score.
"""
import numpy as np
import pytest

from quad_attitude_control.paths import config_dir
from quad_experiments import report
from quad_experiments import floor as fl
from quad_experiments import seed_study
from quad_experiments.compare import run
from quad_scenarios.scenario import load_scenario
from quad_tuning import batch_eval, outputs


def closed_loop_commands(scenario, params, variant):
    """Return the ESC commands [K, 4] a tuned controller flies on the noise-free stand."""
    from quad_attitude_control import interface as itf
    from quad_attitude_control.law import AttitudeLaw
    row = outputs.load_parameter_file(config_dir() / 'tuned' / f'{variant}.yaml')
    row.pop('variant')
    ctrl = AttitudeLaw(variant, dict(row, rate_hz=scenario.rate_hz))
    stand = seed_study.Stand(dict(params, **{'sensor.noise': False}), n=1)
    R = scenario.setpoints(scenario.sample_times())
    U = np.empty((R.shape[0], 4))
    for k in range(R.shape[0]):
        att, rates = stand.measure()
        y = itf.quaternion_to_euler(*itf.euler_to_quaternion(*att[0]))
        U[k] = ctrl.step(R[k], y, rates[0])
        stand.advance(U[k])
    return U


def test_open_loop_replay_of_a_controller_is_its_cost():
    sc = load_scenario('pulse')
    params = seed_study.scenario_stand_params(sc, None)
    U = closed_loop_commands(sc, params, 'it2_fopid')
    st = seed_study.seed_stands(dict(params, **{'sensor.noise': False}), [0])
    Jm, Jt = np.zeros(1), np.zeros(1)
    fl.open_loop_costs(st.Pp, st.Dp, st.X, st.S, st.rng, U[None].copy(),
                       np.ascontiguousarray(sc.setpoints(sc.sample_times())), st.n_sub, st.h,
                       sc.dt, True, 0.0, 1, Jm, Jt)
    tuned = outputs.load_parameter_file(config_dir() / 'tuned' / 'it2_fopid.yaml')
    J, _ = batch_eval.Episodes('pulse', noise=False).params_costs('it2_fopid', [tuned])
    assert Jm[0] == J[0]
    assert 0.0 < Jt[0] < Jm[0]          # no delay on the true attitude


def _scenario(tmp_path, name, last):
    path = tmp_path / f'{name}.yaml'
    path.write_text('duration_s: 1.2\nrate_hz: 50\nsetpoints_deg:\n'
                    f'  roll: [[0, 0], [0.2, 10], [0.6, {last}]]\nplant: {{noise: false}}\n')
    return load_scenario(str(path))


def test_no_preview_of_the_next_setpoint(tmp_path, monkeypatch):
    monkeypatch.setattr(fl, 'FREE_S', 0.1)
    plans = []
    for name, last in (('a', -10), ('b', 5)):
        sc = _scenario(tmp_path, name, last)
        params = seed_study.scenario_stand_params(sc, None)
        U, info = fl.optimise(sc, params, max_iter=8, progress=open('/dev/null', 'w'))
        assert info['cuts_s'] == [0.0, 0.2, 0.6]
        plans.append(U)
    k = 30                                   # the cut at 0.6 s
    assert np.array_equal(plans[0][:k], plans[1][:k])
    assert not np.array_equal(plans[0][k:], plans[1][k:])


@pytest.fixture(scope='module')
def comparison():
    return run('pulse', report.ALL_VARIANTS, n_seeds=30, progress=open('/dev/null', 'w'))


def test_floor_below_every_tuned_variant(comparison):
    s = comparison['summary']
    floor = s['floor']
    assert floor['cached'], 'config/floor should ship the pulse floor of the committed stand'
    for v, row in s['variants'].items():
        assert floor['true'] < row['cost']['true']['low'], v
        assert floor['noise_free'] < row['cost']['noise_free'], v
        assert floor['measured']['high'] < row['cost']['measured']['low'], v
        assert row['x_floor']['true']['low'] > 1.0, v


def test_floor_sequence_stays_in_the_esc_range():
    sc = load_scenario('pulse')
    params = seed_study.scenario_stand_params(sc, None)
    key = fl.cache_key(sc, params)
    with np.load(config_dir() / 'floor' / f'pulse-{key}.npz') as doc:
        U = doc['U']
    assert U.shape == (sc.n_samples, 4)
    assert U.min() >= 1000.0 and U.max() <= 2000.0
