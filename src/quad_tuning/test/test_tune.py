"""The tuning study end to end on a small budget: files, statistics, curves, Wilcoxon, CLI."""
import csv
import json

import numpy as np
import pytest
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


def test_nested_point_flies_exactly_as_it2_fopid():
    """Nested point (gamma, K_i2, alpha = 0, beta = 1): larger variants give it2_fopid's cost."""
    from quad_attitude_control.paths import config_dir
    from quad_tuning.batch_eval import BatchEvaluator
    from quad_tuning.design import FUZZY_VARIANTS, load_space
    it2 = outputs.load_parameter_file(config_dir() / 'tuned' / 'it2_fopid.yaml')
    costs = {}
    for v in FUZZY_VARIANTS:
        space = load_space(v)
        x, exact = tune.nested_start(space, it2)
        assert exact, f'the nested point lies outside the bounds of {v}'
        costs[v] = BatchEvaluator(space, 'pulse', seeds=[1, 2])(x[None, :])[0]
    assert len(set(costs.values())) == 1, costs


def test_adaptive_nl_contains_each_smaller_variant_exactly():
    """adaptive_it2_nl_fopid at the nested point of a smaller variant flies as that one."""
    from quad_attitude_control.paths import config_dir
    from quad_tuning.batch_eval import BatchEvaluator
    from quad_tuning.design import CONTAINS, load_space
    big = load_space('adaptive_it2_nl_fopid')
    for src in CONTAINS['adaptive_it2_nl_fopid'][1:]:
        params = outputs.load_parameter_file(config_dir() / 'tuned' / f'{src}.yaml')
        small = load_space(src)
        x, exact = tune.nested_start(big, params, src)
        assert exact, f'the nested {src} point lies outside the bounds of adaptive_it2_nl_fopid'
        mine = BatchEvaluator(small, 'pulse', seeds=[1, 2])(small.from_params(params)[None, :])
        assert BatchEvaluator(big, 'pulse', seeds=[1, 2])(x[None, :])[0] == mine[0], src
    with pytest.raises(ValueError, match='does not contain'):
        tune.nested_start(load_space('it2_nl_fopid'), params, 'adaptive_it2_fopid')


def test_robust_study_never_ends_worse_than_the_nested_point(tmp_path):
    total = tune.run(['it2_fopid', 'adaptive_it2_nl_fopid'], agents=5, iterations=3, runs=2,
                     seed=4, out_dir=tmp_path, command='test', sink=lambda text: None,
                     protocol='robust', train_seeds=2, refine_iterations=1, accept=False,
                     validation_seeds=0)
    s = json.loads((tmp_path / 'adaptive_it2_nl_fopid.summary.json').read_text())
    it2 = json.loads((tmp_path / 'it2_fopid.summary.json').read_text())
    assert s['train_seeds'] == [1, 2] and s['warm_start']
    assert s['nested']['cost'] == it2['chosen']['train_cost']
    assert max(r['best_cost'] for r in s['runs']) <= s['nested']['cost']
    assert s['chosen']['train_cost'] <= s['nested']['cost']
    assert s['refinement']['costs_after'][0] <= s['refinement']['costs_before'][0]
    # The warm-started variant runs half the GWO iterations (round(0.5 x 3) = 2), it2_fopid all.
    assert s['warm_iterations'] == s['iterations'] == s['convergence']['to_iteration'] == 2
    assert it2['iterations'] == it2['convergence']['to_iteration'] == 3
    assert len(s['convergence']['change_per_run']) == 2
    assert 'last_quarter_change' in s['refinement']
    held = s['heldout']
    assert held['seeds'] == [tune.HELDOUT_SEED0, tune.HELDOUT_SEED0 + tune.HELDOUT_SEEDS - 1]
    assert np.isclose(held['gap_pct'], 100 * (held['train_cost'] - held['mean']) / held['mean'])
    assert total['variants']['adaptive_it2_nl_fopid']['nested']['cost'] == s['nested']['cost']


def test_the_tuner_never_overwrites_config_tuned_unless_told(tmp_path, monkeypatch, capsys):
    """Without --out the study goes to results/tuning/<time>/ and says where."""
    from quad_attitude_control import paths
    from quad_attitude_control.paths import config_dir
    committed = {p.name: p.read_bytes() for p in (config_dir() / 'tuned').iterdir()}
    monkeypatch.setattr(paths, 'results_dir', lambda: tmp_path / 'results')
    assert tune.main(['--variant', 'pid', '--agents', '3', '--iterations', '1', '--runs', '1',
                      '--protocol', 'paper']) == 0
    out = capsys.readouterr().out
    written = list((tmp_path / 'results' / 'tuning').iterdir())
    assert len(written) == 1 and (written[0] / 'pid.yaml').exists()
    assert f'outputs in {written[0]}' in out
    assert {p.name: p.read_bytes() for p in (config_dir() / 'tuned').iterdir()} == committed
    assert tune.main(['--variant', 'pid', '--merge']) == 2
    assert '--merge needs --out' in capsys.readouterr().err


def test_validation_seeds_rank_the_final_candidates(tmp_path):
    """With V validation seeds the chosen set's cost is the (K, V)-weighted mean of both."""
    tune.run(['pid'], agents=4, iterations=2, runs=2, seed=5, out_dir=tmp_path, command='test',
             sink=lambda text: None, protocol='robust', train_seeds=1, refine_iterations=0,
             accept=False, validation_seeds=2)
    s = json.loads((tmp_path / 'pid.summary.json').read_text())
    assert s['validation_seeds'] == [tune.VALIDATION_SEED0, tune.VALIDATION_SEED0 + 1]
    chosen = s['chosen']
    run = int(chosen['source'].split()[-1])
    train = s['runs'][run]['best_cost']
    assert np.isclose(chosen['train_cost'], (1 * train + 2 * chosen['validation_cost']) / 3)


def test_plant_params_option_is_for_the_batch_evaluator(capsys, tmp_path):
    assert tune.main(['--variant', 'pid', '--evaluator', 'graph', '--plant-params',
                      str(tmp_path / 'x.yaml')]) == 2
    assert 'batch evaluator' in capsys.readouterr().err


def test_plant_params_missing_file_is_one_sentence(capsys, tmp_path):
    assert tune.main(['--variant', 'pid', '--plant-params', str(tmp_path / 'none.yaml')]) == 2
    assert 'not found' in capsys.readouterr().err


def test_refinement_stops_when_converged_and_never_gets_worse():
    from types import SimpleNamespace
    space = SimpleNamespace(lower=np.zeros(3), upper=np.ones(3))
    target = np.array([0.3, 0.71, 0.5])
    calls = []

    def cost(X):
        calls.append(len(X))
        return np.sum((X - target) ** 2, axis=1)
    x0 = np.array([[0.9, 0.1, 0.5], [0.31, 0.7, 0.5]])
    x, j, done = tune.refine(cost, space, x0, cost(x0), iterations=200)
    assert done < 200 and np.all(j <= cost(x0))
    assert np.allclose(x, target, atol=0.05 / 64)
    assert calls[-1] <= 2 * 2 * 3          # converged starts are no longer probed


def test_pid_equivalent_flies_close_to_the_pid(tmp_path):
    """
    The it2_fopid start made from a PID flies its steps within 50 % of the PID's IAE.

    Within 25 % before the integration bands (5907b1f, 30e6da8); with them 54.3 (PID) against
    74.0 deg s (+36 %): the fuzzy set integrates w (P and D inputs) and the PID e, and each band
    holds a different integral; since the PID's band is 0.10 rad (session 11; the fuzzy band is
    0.25 rad at the equivalent's input scale) 51.7 against 74.0 (+43 %). A start for GWO, not a
    copy of the PID.
    """
    from quad_tuning.acceptance import episode_checks
    from quad_tuning.design import pid_equivalent
    from quad_tuning.longrun import fly
    pid = {f'{a}.pid_{k}': v for a in ('roll', 'pitch', 'yaw')
           for k, v in (('kp', 0.5), ('ki', 0.15), ('kd', 0.09))}
    it2 = pid_equivalent(pid)
    assert it2['roll.k1'] * it2['roll.kd'] == pytest.approx(0.09)
    assert it2['roll.k2'] * it2['roll.kp'] == pytest.approx(0.15)
    assert (it2['roll.k1'] * it2['roll.kp'] + it2['roll.k2'] * it2['roll.kd']
            == pytest.approx(0.5))
    a = episode_checks(fly('pid', pid, 'steps', noise=False))
    b = episode_checks(fly('it2_fopid', {k: v for k, v in it2.items() if k != 'variant'},
                           'steps', noise=False))
    assert a['ok'] and b['ok'], (a['reasons'], b['reasons'])
    assert 0.75 < b['iae_deg_s'] / a['iae_deg_s'] < 1.50, (a['iae_deg_s'], b['iae_deg_s'])


def test_robust_study_tunes_pid_first_and_starts_it2_fopid_at_its_equivalent(tmp_path):
    tune.run(['it2_fopid', 'pid'], agents=4, iterations=2, runs=1, seed=3, out_dir=tmp_path,
             command='test', sink=lambda text: None, protocol='robust', scenario='pulse',
             train_seeds=1, refine_iterations=1, accept=False, validation_seeds=0)
    pid = json.loads((tmp_path / 'pid.summary.json').read_text())
    it2 = json.loads((tmp_path / 'it2_fopid.summary.json').read_text())
    assert 'nested' not in pid or pid['nested'] is None
    assert it2['nested']['source'] == 'pid of this study' and not it2['nested']['exact']
    assert it2['iterations'] == 2                   # a start, not a nesting: full iterations
    assert it2['chosen']['train_cost'] <= it2['nested']['cost']
