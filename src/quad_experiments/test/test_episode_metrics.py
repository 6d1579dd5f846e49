"""
The seed study's episode loop (quad_experiments.episode_metrics) against the tuner's and Python's.

GIVEN tuned gains and held-out noise seeds WHEN episode_metrics flies them THEN its measured
total equals batch_eval.episode_costs bit for bit (the tuner's cost of the same stand and seed),
and its per-axis metrics on the measured and the true attitude equal quad_scenarios.metrics on a
trajectory recorded sample by sample through the Python classes.
"""
import numpy as np
import pytest

from quad_attitude_control import interface as itf
from quad_attitude_control.law import AttitudeLaw
from quad_attitude_control.paths import config_dir
from quad_experiments import episode_metrics as em
from quad_experiments.seed_study import SeedStudy, held_out_seeds
from quad_plant_sim.stand import Stand
from quad_scenarios import metrics
from quad_tuning import batch_eval, design, outputs

SEEDS = [1000, 1001, 1017]


def tuned(variant):
    return outputs.load_parameter_file(config_dir() / 'tuned' / f'{variant}.yaml')


@pytest.fixture(scope='module')
def study():
    return SeedStudy('pulse', seeds=SEEDS)


@pytest.mark.parametrize('variant', design.VARIANTS)
def test_measured_total_is_episode_costs_bit_for_bit(variant, study):
    res = study.run(variant, tuned(variant))
    base = batch_eval.default_plant_params()
    for i, seed in enumerate(SEEDS):
        ep = batch_eval.Episodes('pulse', plant_params=dict(base, **{'sensor.seed': seed}))
        J, status = ep.params_costs(variant, [tuned(variant)])
        assert res['J'][i] == J[0], (variant, seed, res['J'][i], J[0])
        assert res['status'][i] == status[0] == batch_eval.ST_DONE
    assert len(set(res['J'].tolist())) == len(SEEDS)      # the seeds do draw different noise
    clean = batch_eval.Episodes('pulse', noise=False).params_costs(variant, [tuned(variant)])
    assert res['J_noise_free'] == clean[0][0]


def test_penalty_and_status_as_episode_costs(study):
    # largest gains and orders drive the stand onto its stops: the same penalty and status
    space = design.load_space('it2_fopid')
    bad = space.to_params(space.upper)
    res = study.run('it2_fopid', bad)
    base = batch_eval.default_plant_params()
    ep = batch_eval.Episodes('pulse', plant_params=dict(base, **{'sensor.seed': SEEDS[0]}))
    J, status = ep.params_costs('it2_fopid', [bad])
    assert status[0] in (batch_eval.ST_PINNED, batch_eval.ST_NONFINITE)
    assert res['J'][0] == J[0] and res['status'][0] == status[0]
    assert res['J_true'][0] == batch_eval.PENALTY


def python_episode(variant, params, seed):
    """Fly one seed through AttitudeLaw + Stand; return (measured err, true err) [K, 3] rad."""
    study = SeedStudy('pulse', seeds=[seed])
    stand = Stand(dict(study.params, **{'sensor.seed': seed}), n=1)
    row = dict(params, rate_hz=study.scenario.rate_hz)
    row.pop('variant', None)
    ctrl = AttitudeLaw(variant, row)
    K = study.R.shape[0]
    y, x = np.empty((K, 3)), np.empty((K, 3))
    for k in range(K):
        x[k] = stand.true_attitude()[0]
        att, rates = stand.measure()
        y[k] = itf.quaternion_to_euler(*itf.euler_to_quaternion(*att[0]))
        stand.advance(ctrl.step(study.R[k], y[k], rates[0]))
    wrap = lambda e: np.concatenate(  # noqa: E731
        [e[:, :2], (e[:, 2:] + np.pi) % (2 * np.pi) - np.pi], axis=1)
    return wrap(study.R - y), wrap(study.R - x), study.ts


@pytest.mark.parametrize('variant', ['adaptive_it2_nl_fopid', 'pid'])
def test_axis_metrics_equal_metrics_module_on_both_scores(variant, study):
    res = study.run(variant, tuned(variant))
    err_y, err_x, dt = python_episode(variant, tuned(variant), SEEDS[1])
    for score, err in ((em.MEASURED, err_y), (em.TRUE, err_x)):
        ref = metrics.axis_metrics(err, dt)
        got = res['metrics'][1, score]
        np.testing.assert_allclose(got[em.IAE], ref['iae_deg_s'], rtol=1e-9)
        np.testing.assert_allclose(got[em.MAE], ref['mae_deg'], rtol=1e-9)
        np.testing.assert_allclose(got[em.RMSE], ref['rmse_deg'], rtol=1e-9)
    # noise only in the metric: the true error is the smaller one on the held yaw
    assert res['metrics'][1, em.TRUE, em.RMSE, 2] < res['metrics'][1, em.MEASURED, em.RMSE, 2]


def test_held_out_seeds_stay_clear_of_the_tuners():
    assert held_out_seeds(30) == list(range(1000, 1030))
    with pytest.raises(ValueError, match='held-out seeds start at 1000'):
        held_out_seeds(30, first=1)
    with pytest.raises(ValueError, match='at least 2 seeds'):
        held_out_seeds(1)
