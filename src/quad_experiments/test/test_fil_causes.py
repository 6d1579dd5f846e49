"""
fil_causes: the simulation's loop with FIL's differences switched on one at a time.

GIVEN the loop with no effect on THEN it costs what the batch simulation does (it is the
simulation's loop, so every row is a change against the simulation). GIVEN the pulse-tuned
IT2-FLC + nonlinear FOPID that FIL showed it with (config/tuned of 9597203, kept in data/: the
suite-tuned set that replaced it is its nested linear point, with a delay margin, and body
rates cost it only +6 %) on the pulse scenario's first 8 s (roll and pitch both at 15 deg from
4 s on) WHEN the controller gets the gyro's body rates as e-dot's rates (serial_bridge before
issue 24's fix) THEN the cost rises by over 15 %, most of it in yaw (measured: 4.38 -> 5.44 deg
s, yaw IAE 0.36 -> 0.91); the model of the FIL loop (firmware estimate, FIL's 11 ms from frame
to pulse, whole-us pulses, telemetry resolution) shows the same yaw oscillation with the body
rates (J 4.95, yaw 0.87; FIL itself flew 5.25) and none with the Euler rates (3.71, yaw 0.16;
FIL: 3.90), where it is not dearer than the simulation.
"""
import dataclasses
from pathlib import Path

import pytest

from quad_experiments import fil_causes as fc
from quad_experiments.gains import gains
from quad_experiments.seed_study import plant_file_params, SeedStudy
from quad_scenarios.scenario import load_scenario
from quad_tuning.outputs import load_parameter_file

SEED = 1000
PULSE_NL = load_parameter_file(Path(__file__).parent / 'data' / 'pulse_9597203_it2_nl_fopid.yaml')


def _scenario(duration_s):
    return dataclasses.replace(load_scenario('pulse'), duration_s=duration_s)


@pytest.mark.parametrize('variant', ['pid', 'it2_nl_fopid'])
def test_no_effect_is_the_batch_simulation(variant):
    sc, base = _scenario(4.0), plant_file_params(None)
    params = gains(variant)[0]
    (sim,) = SeedStudy(sc, base, [SEED]).run(variant, params)['J']
    assert fc.fly(variant, params, sc, base, SEED)['J'] == pytest.approx(sim, rel=1e-9)


def test_body_rates_make_the_nonlinear_fopid_oscillate_in_yaw():
    sc, base = _scenario(8.0), plant_file_params(None)
    params = {k: v for k, v in PULSE_NL.items() if k != 'variant'}
    euler = fc.fly('it2_nl_fopid', params, sc, base, SEED)
    body = fc.fly('it2_nl_fopid', params, sc, base, SEED, ('body_rates',))
    fil = ('firmware', 'link_delay', 'esc_us', 'telemetry')
    fixed = fc.fly('it2_nl_fopid', params, sc, base, SEED, fil)
    before = fc.fly('it2_nl_fopid', params, sc, base, SEED, fil + ('body_rates',))
    print(f'J Euler rates {euler["J"]:.3f} (yaw {euler["yaw"]:.3f}), body rates '
          f'{body["J"]:.3f} (yaw {body["yaw"]:.3f}); FIL model {fixed["J"]:.3f} (yaw '
          f'{fixed["yaw"]:.3f}), with body rates {before["J"]:.3f} (yaw {before["yaw"]:.3f})')
    assert body['J'] > 1.15 * euler['J']
    assert body['yaw'] > 2.0 * euler['yaw']
    assert fixed['J'] <= euler['J']
    assert before['yaw'] > 3.0 * fixed['yaw'] and before['J'] > 1.2 * fixed['J']


def test_an_unknown_effect_is_refused():
    with pytest.raises(ValueError, match='unknown effect'):
        fc.fly('pid', gains('pid')[0], _scenario(0.1), plant_file_params(None), SEED,
               ('wind',))
