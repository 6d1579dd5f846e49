"""Tuning on an identified stand: `tune --plant-params FILE` with a file as identify writes."""
import json

from quad_identification.params_file import base_plant_file, load_plant_params, write_plant_file
from quad_tuning import outputs, tune
from quad_tuning.batch_eval import Episodes


def test_plant_params_option_tunes_on_that_stand(tmp_path):
    # A stand with half the roll/pitch inertia and more friction (a file as identify writes).
    plant = write_plant_file(tmp_path / 'plant_sim.other.yaml', base_plant_file(),
                             {'model.ixx': 0.0035, 'model.iyy': 0.0035,
                              'stand.viscous_friction_roll': 0.004}, 'test stand')
    assert tune.main(['--variant', 'pid', '--agents', '4', '--iterations', '2', '--runs', '1',
                      '--protocol', 'paper', '--plant-params', str(plant),
                      '--out', str(tmp_path)]) == 0
    best = json.loads((tmp_path / 'pid.summary.json').read_text())['statistics']['best']
    params = outputs.load_parameter_file(tmp_path / 'pid.yaml')
    on_file = Episodes('pulse', load_plant_params(plant)).params_costs('pid', [params])[0][0]
    on_default = Episodes('pulse').params_costs('pid', [params])[0][0]
    assert on_file == best and on_default != best
