"""
Statistics of a seed study: mean with a t-based confidence interval, paired comparisons.

Pure numpy/scipy. A paired comparison uses the same held-out seeds for both variants, so the
per-seed differences d_s = a_s - b_s carry the comparison (DESIGN §6).
"""
import math

import numpy as np
from scipy import stats as sps

LEVEL = 0.95     # confidence level of every interval
ALPHA = 0.05     # a paired test separates two variants when its p is below this


def mean_ci(x, level=LEVEL):
    """
    Return {'mean', 'half', 'low', 'high', 'n', 'std'} of samples x (t-based interval).

    half = t_{(1+level)/2, n-1} · s / sqrt(n), s the sample standard deviation (ddof = 1).
    A single sample has an infinite half width; identical samples a zero one.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    n = x.size
    if n == 0:
        raise ValueError('mean_ci needs at least one sample.')
    mean = float(np.mean(x))
    if n == 1:
        return {'mean': mean, 'half': math.inf, 'low': -math.inf, 'high': math.inf, 'n': 1,
                'std': math.nan}
    std = float(np.std(x, ddof=1))
    half = float(sps.t.ppf(0.5 + 0.5 * level, n - 1) * std / math.sqrt(n))
    return {'mean': mean, 'half': half, 'low': mean - half, 'high': mean + half, 'n': int(n),
            'std': std}


def wilcoxon_p(d):
    """Return the two-sided Wilcoxon signed-rank p of paired differences d (1.0 if all zero)."""
    d = np.asarray(d, dtype=np.float64).ravel()
    if not np.any(d != 0.0):
        return 1.0
    return float(sps.wilcoxon(d, zero_method='wilcox', alternative='two-sided').pvalue)


def paired(a, b, level=LEVEL):
    """
    Return the paired comparison of a against b (same seeds, lower is better).

    {'diff': mean_ci(a - b), 'p': Wilcoxon p, 'wins': seeds where a < b, 'losses': a > b,
    'ties', 'seeds', 'separated': p < ALPHA, 'better': 'a' | 'b' | None}.
    """
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f'paired samples differ in length ({a.size} vs {b.size}).')
    d = a - b
    p = wilcoxon_p(d)
    diff = mean_ci(d, level)
    separated = p < ALPHA
    better = None
    if separated:
        # the side the signed ranks lean to (the statistic the test is built on)
        nz = d[d != 0.0]
        signed = float(np.sum(np.sign(nz) * sps.rankdata(np.abs(nz))))
        better = 'a' if signed < 0.0 else 'b'
    return {'diff': diff, 'p': p, 'wins': int(np.sum(d < 0)), 'losses': int(np.sum(d > 0)),
            'ties': int(np.sum(d == 0)), 'seeds': int(d.size), 'separated': bool(separated),
            'better': better}
