"""The seed study's statistics (quad_experiments.stats) on distributions with known answers."""
import math

import numpy as np
import pytest

from quad_experiments import stats


def test_t_interval_by_hand():
    ci = stats.mean_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    # s = sqrt(2.5), t_{0.975, 4} = 2.7764451051977987
    assert ci['mean'] == 3.0 and ci['n'] == 5
    assert math.isclose(ci['half'], 2.7764451051977987 * math.sqrt(2.5) / math.sqrt(5),
                        rel_tol=1e-12)
    assert math.isclose(ci['low'], 3.0 - ci['half']) and math.isclose(ci['high'], 3 + ci['half'])


def test_t_interval_covers_95_percent_of_normal_means_where_z_does_not():
    # 4000 samples of n = 5 from N(10, 2): the t interval covers the true mean in 95 % of them
    # (binomial 99.9 % band 93.9-96.1 %); the normal-quantile interval (1.96) covers ~88 %.
    rng = np.random.default_rng(5)
    x = rng.normal(10.0, 2.0, (4000, 5))
    cover_t = np.mean([stats.mean_ci(row)['low'] <= 10.0 <= stats.mean_ci(row)['high']
                       for row in x])
    half_z = 1.959964 * x.std(axis=1, ddof=1) / math.sqrt(5)
    cover_z = np.mean(np.abs(x.mean(axis=1) - 10.0) <= half_z)
    assert 0.939 <= cover_t <= 0.961, cover_t
    assert cover_z < 0.91, cover_z


def test_degenerate_samples():
    assert stats.mean_ci([2.0])['half'] == math.inf
    assert stats.mean_ci([2.0, 2.0, 2.0])['half'] == 0.0
    with pytest.raises(ValueError):
        stats.mean_ci([])


def test_paired_all_one_sign_is_exact_wilcoxon():
    b = np.linspace(50.0, 60.0, 30)
    a = b - 0.1 * (1.0 + np.arange(30) / 30.0)     # a better on every seed
    res = stats.paired(a, b)
    assert res['wins'] == 30 and res['losses'] == 0 and res['seeds'] == 30
    assert math.isclose(res['p'], 2.0 / 2 ** 30, rel_tol=1e-9)   # exact two-sided p
    assert res['separated'] and res['better'] == 'a'
    assert stats.paired(b, a)['better'] == 'b'
    assert res['diff']['high'] < 0.0


def test_paired_noise_only_is_not_separated_at_the_nominal_rate():
    rng = np.random.default_rng(9)
    rejections = 0
    for _ in range(400):
        base = rng.normal(55.0, 3.0, 30)
        rejections += stats.paired(base + rng.normal(0, 1, 30), base + rng.normal(0, 1, 30))[
            'separated']
    assert 0.02 <= rejections / 400 <= 0.09, rejections / 400


def test_paired_needs_same_seeds():
    assert stats.paired([1.0, 1.0], [1.0, 1.0])['p'] == 1.0
    with pytest.raises(ValueError, match='differ in length'):
        stats.paired([1.0, 2.0], [1.0])


def test_findings_name_the_unconverged_tuned_sets(tmp_path):
    import json
    from quad_experiments.findings import search_caveat
    summary = {'variants': {'it2_fopid': {}, 'pid': {}}}
    (tmp_path / 'it2_fopid.summary.json').write_text(json.dumps({
        'refinement': {'converged': False, 'iterations': 100}, 'runs_requested': 30,
        'convergence': {'runs_improving_over_0_5': 30}}))
    (tmp_path / 'pid.summary.json').write_text(json.dumps({
        'refinement': {'converged': True, 'iterations': 37},
        'convergence': {'runs_improving_over_0_5': 0}}))
    text = search_caveat(summary, tmp_path)
    assert 'it2_fopid (refinement stopped at its cap of 100 iterations, 30/30 GWO runs' in text
    assert text.count('(refinement') == 1        # pid converged: not named
    (tmp_path / 'it2_fopid.summary.json').unlink()
    assert search_caveat(summary, tmp_path) == ''
