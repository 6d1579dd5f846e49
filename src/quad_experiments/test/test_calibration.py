"""
The stand's sensor noise = the paper's stand (issue 14 section 2, DESIGN §6).

GIVEN the default stand (config/plant_sim.yaml = params.py defaults) WHEN every tuned variant
holds yaw on `pulse` over 30 held-out seeds THEN its measured yaw MAE and RMSE lie inside the
paper's Table 5 ranges; the former level (config/plant_profiles/noisy.yaml) does not.
"""
import numpy as np
import pytest

from quad_attitude_control.paths import config_dir
from quad_experiments import report
from quad_experiments import calibration as cal
from quad_experiments import episode_metrics as em
from quad_experiments import seed_study
from quad_experiments.gains import gains
from quad_plant_sim.params import BY_NAME
from quad_tuning.outputs import load_parameter_file


def yaw(plant_params):
    study = seed_study.SeedStudy('pulse', plant_params, seed_study.held_out_seeds(30))
    out = {}
    for v in report.FUZZY_VARIANTS:
        m = study.run(v, gains(v)[0])['metrics'][:, em.MEASURED]
        out[v] = (float(np.mean(m[:, em.MAE, 2])), float(np.mean(m[:, em.RMSE, 2])))
    return out


def test_default_held_yaw_is_in_the_papers_range():
    for v, (mae, rmse) in yaw(None).items():
        assert 0.10 <= mae <= 0.64, (v, mae)
        assert 0.04 <= rmse <= 0.18, (v, rmse)


def test_noisy_profile_is_the_former_level_outside_the_range():
    noisy = seed_study.plant_file_params(config_dir() / 'plant_profiles' / 'noisy.yaml')
    for v, (mae, rmse) in yaw(noisy).items():
        assert mae > 1.0 and rmse > 0.3, (v, mae, rmse)


def test_config_file_and_params_table_agree():
    values = load_parameter_file(config_dir() / 'plant_sim.yaml', 'plant_sim')
    for name, p in BY_NAME.items():
        assert name in values, name
        assert float(values[name]) == float(p.default), (name, values[name], p.default)


def test_noisy_profile_differs_only_in_the_noise_terms():
    default = load_parameter_file(config_dir() / 'plant_sim.yaml', 'plant_sim')
    noisy = load_parameter_file(config_dir() / 'plant_profiles' / 'noisy.yaml', 'plant_sim')
    assert default.keys() == noisy.keys()
    for k in default:
        if k in cal.NOISE_TERMS:
            assert noisy[k] == pytest.approx(10.0 * default[k], rel=1e-12), k
        else:
            assert noisy[k] == default[k], k


def test_choose_takes_the_largest_margin_inside_the_range():
    ci = lambda x: {'mean': x}  # noqa: E731
    curves = {'a': {'mae': [ci(0.05), ci(0.3), ci(0.6), ci(2.0)],
                    'rmse': [ci(0.02), ci(0.09), ci(0.17), ci(0.6)]}}
    assert cal.choose([0.01, 0.1, 0.3, 1.0], curves) == (0.1, 1)
    outside = {'a': {'mae': [ci(2.0)], 'rmse': [ci(1.0)]}}
    assert cal.choose([1.0], outside) == (1.0, 0)
