"""
The comparison's statistics: every variant's seed study summarised, every pair tested.

`summarise(studies, floor)` turns the per-seed arrays of seed_study.SeedStudy.run into the
figures the report shows: mean ± 95 % CI (t-based) of the cost and of IAE/MAE/RMSE per axis on
the measured and on the true attitude, the noise-free cost, each variant as × floor, and the
paired comparison (Wilcoxon signed-rank p, wins/seeds) of every pair of variants on both
scores. Pure: no ROS, no files.
"""
from itertools import combinations

import numpy as np

from quad_experiments.report import AXES

from . import episode_metrics as em
from . import stats

SCORES = em.SCORES                      # 'measured', 'true'
METRICS = em.METRIC_NAMES               # 'iae', 'mae', 'rmse'
UNITS = {'iae': 'deg s', 'mae': 'deg', 'rmse': 'deg', 'cost': 'deg s', 'x_floor': '-',
         'p': '-', 'wins': 'seeds'}


def _ci(x):
    c = stats.mean_ci(x)
    return {k: c[k] for k in ('mean', 'half', 'low', 'high', 'n', 'std')}


def variant_summary(res, floor=None):
    """Return one variant's figures: cost CIs, axis CIs per score, noise-free, x floor."""
    m = res['metrics']
    out = {
        'cost': {'measured': _ci(res['J']), 'true': _ci(res['J_true']),
                 'noise_free': res['J_noise_free']},
        'axes': {score: {axis: {metric: _ci(m[:, s, k, j]) for k, metric in enumerate(METRICS)}
                         for j, axis in enumerate(AXES)} for s, score in enumerate(SCORES)},
        'noise_free_axes': {axis: {metric: float(res['metrics_noise_free'][em.MEASURED, k, j])
                                   for k, metric in enumerate(METRICS)}
                            for j, axis in enumerate(AXES)},
        'completed': int(np.sum(res['status'] == 0)),
        'per_seed': {'seeds': list(res['seeds']), 'measured': res['J'].tolist(),
                     'true': res['J_true'].tolist()},
    }
    if floor is not None:
        out['x_floor'] = x_floor(res, floor)
    return out


def x_floor(res, floor):
    """Return {score: mean_ci of J / floor_J per seed} (measured floor per seed, true floor)."""
    meas = np.asarray(floor['measured_per_seed'], dtype=float)
    return {'measured': _ci(res['J'] / meas), 'true': _ci(res['J_true'] / floor['true']),
            'noise_free': res['J_noise_free'] / floor['noise_free']}


def pairs(studies):
    """Return {score: [paired(a, b) with 'a', 'b']} for every pair of variants on both scores."""
    key = {'measured': 'J', 'true': 'J_true'}
    out = {}
    for score in SCORES:
        rows = []
        for a, b in combinations(studies, 2):
            res = stats.paired(studies[a][key[score]], studies[b][key[score]])
            res.update(a=a, b=b)
            rows.append(res)
        out[score] = rows
    return out


def summarise(studies, floor=None):
    """Return {'variants': {v: variant_summary}, 'paired': pairs(studies), 'floor': floor}."""
    return {'variants': {v: variant_summary(r, floor) for v, r in studies.items()},
            'paired': pairs(studies), 'floor': floor, 'level': stats.LEVEL,
            'alpha': stats.ALPHA, 'units': UNITS}


def find_pair(summary, score, a, b):
    """Return the paired row of (a, b) on `score` oriented as a against b, or None."""
    for row in summary['paired'][score]:
        if (row['a'], row['b']) == (a, b):
            return row
        if (row['a'], row['b']) == (b, a):
            flipped = dict(row, a=a, b=b, wins=row['losses'], losses=row['wins'])
            flipped['better'] = {'a': 'b', 'b': 'a'}.get(row['better'])
            d = row['diff']
            flipped['diff'] = dict(d, mean=-d['mean'], low=-d['high'], high=-d['low'])
            return flipped
    return None
