"""
The committed tuned gains (config/tuned, GWO on `pulse`) beat the presets and defaults; stable.

For every variant, on the tuning scenario: J(tuned) < J(Table 4 preset in config/controller)
and J(tuned) < J(untuned defaults of params.py); the tuned controller flies the whole episode
inside the envelope (no penalty) with and without sensor noise.
"""
import pytest
from quad_attitude_control.paths import config_dir

from quad_tuning import batch_eval, design, outputs


@pytest.fixture(scope='module')
def episodes():
    """Return the pulse scenario with its own plant options and its noise-free twin."""
    return batch_eval.Episodes('pulse'), batch_eval.Episodes('pulse', noise=False)


@pytest.mark.parametrize('variant', design.VARIANTS)
def test_tuned_gains_beat_preset_and_defaults(variant, episodes):
    tuned = outputs.load_parameter_file(config_dir() / 'tuned' / f'{variant}.yaml')
    preset = outputs.load_parameter_file(config_dir() / 'controller' / f'{variant}.yaml')
    assert tuned['variant'] == variant
    noisy, clean = episodes
    J, status = noisy.params_costs(variant, [tuned, preset, {}])
    assert status[0] == batch_eval.ST_DONE and J[0] < batch_eval.PENALTY
    assert J[0] < J[1], f'{variant}: tuned {J[0]:.2f} vs preset {J[1]:.2f} deg s'
    assert J[0] < J[2], f'{variant}: tuned {J[0]:.2f} vs defaults {J[2]:.2f} deg s'
    Jc, status_c = clean.params_costs(variant, [tuned])
    assert status_c[0] == batch_eval.ST_DONE and Jc[0] < batch_eval.PENALTY
