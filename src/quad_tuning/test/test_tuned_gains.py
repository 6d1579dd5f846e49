"""
The committed tuned gains (config/tuned, the robust protocol on the suite) are stable.

They beat the presets and defaults where they were tuned. For every variant, on the training
suite config/suites/train.yaml (every member on its stand, training noise seeds 1 and 2, the
cost the tuner minimised): J(tuned) < J(Table 4 preset in
config/controller) and J(tuned) < J(untuned defaults of params.py). On `pulse` (not trained on
since the suite protocol) the tuned controller flies the whole episode inside the envelope (no
penalty) with and without sensor noise.
"""
import numpy as np
import pytest
from quad_attitude_control.paths import config_dir

from quad_tuning import batch_eval, design, outputs
from quad_tuning.suite import load_suite

SEEDS = (1, 2)


@pytest.fixture(scope='module')
def episodes():
    """Return the pulse scenario with its own plant options and its noise-free twin."""
    return batch_eval.Episodes('pulse'), batch_eval.Episodes('pulse', noise=False)


@pytest.fixture(scope='module')
def suite_episodes():
    """Return the training suite's episodes: every member on its stand, each training seed."""
    members = batch_eval.member_stands(load_suite('train'))
    return [batch_eval.Episodes(sc, pp, None, True, seed) for _, sc, pp in members
            for seed in SEEDS]


@pytest.mark.parametrize('variant', design.VARIANTS)
def test_tuned_gains_beat_preset_and_defaults_on_the_training_suite(variant, suite_episodes):
    tuned = outputs.load_parameter_file(config_dir() / 'tuned' / f'{variant}.yaml')
    preset = outputs.load_parameter_file(config_dir() / 'controller' / f'{variant}.yaml')
    assert tuned['variant'] == variant
    J = np.zeros(3)
    for ep in suite_episodes:
        costs, status = ep.params_costs(variant, [tuned, preset, {}])
        assert status[0] == batch_eval.ST_DONE, ep.scenario.name
        J += costs
    J /= len(SEEDS)
    assert J[0] < J[1], f'{variant}: tuned {J[0]:.2f} vs preset {J[1]:.2f} deg s'
    assert J[0] < J[2], f'{variant}: tuned {J[0]:.2f} vs defaults {J[2]:.2f} deg s'


@pytest.mark.parametrize('variant', design.VARIANTS)
def test_tuned_gains_fly_pulse_inside_the_envelope(variant, episodes):
    tuned = outputs.load_parameter_file(config_dir() / 'tuned' / f'{variant}.yaml')
    noisy, clean = episodes
    for ep in (noisy, clean):
        J, status = ep.params_costs(variant, [tuned])
        assert status[0] == batch_eval.ST_DONE and J[0] < batch_eval.PENALTY
