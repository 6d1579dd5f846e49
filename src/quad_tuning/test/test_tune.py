"""The tuning study end to end on a small budget: files, statistics, curves, Wilcoxon, CLI."""
import csv
import json

import numpy as np
from quad_attitude_control import params as cparams

from quad_tuning import outputs, tune


def test_small_study_writes_every_output(tmp_path):
    total = tune.run(['pid', 'it2_fopid'], agents=6, iterations=4, runs=3, seed=2,
                     out_dir=tmp_path, command='test', sink=lambda text: None)
    for v in ('pid', 'it2_fopid'):
        summary = json.loads((tmp_path / f'{v}.summary.json').read_text())
        costs = np.array([r['best_cost'] for r in summary['runs']])
        stats = summary['statistics']
        assert stats['best'] == costs.min() and stats['worst'] == costs.max()
        assert np.isclose(stats['median'], np.median(costs))
        assert np.isclose(stats['std'], costs.std(ddof=1))
        assert [r['spawn_key'] for r in summary['runs']] == [[0], [1], [2]]
        params = outputs.load_parameter_file(tmp_path / f'{v}.yaml')
        assert params['variant'] == v
        assert cparams.check_all(cparams.complete(params)) is None
        with open(tmp_path / f'{v}.curves.csv') as f:
            rows = list(csv.reader(f))
        assert len(rows) == 1 + 4
        last = np.array([float(c) for c in rows[-1][5:]])
        np.testing.assert_allclose(last, costs)
        assert (tmp_path / f'{v}.curves.png').stat().st_size > 1000
    p = total['wilcoxon_ranksum_p']['pid']['it2_fopid']
    assert 0.0 < p <= 1.0 and p == total['wilcoxon_ranksum_p']['it2_fopid']['pid']
    assert (tmp_path / 'convergence.png').exists()
    assert json.loads((tmp_path / 'summary.json').read_text())['variants'].keys() == {
        'pid', 'it2_fopid'}


def test_cli_rejects_bad_input_with_one_sentence(capsys):
    assert tune.main(['--variant', 'lqr']) == 2
    assert 'Unknown variant' in capsys.readouterr().err
    assert tune.main(['--variant', 'all', '--bounds', 'x.yaml']) == 2
    assert 'one variant' in capsys.readouterr().err


def test_plant_params_option_tunes_on_that_stand(tmp_path):
    # A stand with half the roll/pitch inertia and more friction (a file as identify writes).
    from quad_tuning.batch_eval import Episodes
    from quad_tuning.identify.params_file import (base_plant_file, load_plant_params,
                                                  write_plant_file)
    plant = write_plant_file(tmp_path / 'plant_sim.other.yaml', base_plant_file(),
                             {'model.ixx': 0.0035, 'model.iyy': 0.0035,
                              'stand.viscous_friction_roll': 0.004}, 'test stand')
    assert tune.main(['--variant', 'pid', '--agents', '4', '--iterations', '2', '--runs', '1',
                      '--plant-params', str(plant), '--out', str(tmp_path)]) == 0
    best = json.loads((tmp_path / 'pid.summary.json').read_text())['statistics']['best']
    params = outputs.load_parameter_file(tmp_path / 'pid.yaml')
    on_file = Episodes('pulse', load_plant_params(plant)).params_costs('pid', [params])[0][0]
    on_default = Episodes('pulse').params_costs('pid', [params])[0][0]
    assert on_file == best and on_default != best


def test_plant_params_option_is_for_the_batch_evaluator(capsys, tmp_path):
    assert tune.main(['--variant', 'pid', '--evaluator', 'graph', '--plant-params',
                      str(tmp_path / 'x.yaml')]) == 2
    assert 'batch evaluator' in capsys.readouterr().err


def test_plant_params_missing_file_is_one_sentence(capsys, tmp_path):
    assert tune.main(['--variant', 'pid', '--plant-params', str(tmp_path / 'none.yaml')]) == 2
    assert 'not found' in capsys.readouterr().err
