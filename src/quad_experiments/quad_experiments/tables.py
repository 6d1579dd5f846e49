"""
The comparison's tables as Markdown, with units in every header (issue 19 item 8).

A cell "m ± h" is the mean over the held-out seeds and the half width of its 95 % t interval.
"""
from quad_experiments.report import AXES, FUZZY_VARIANTS, LABELS, METRICS, paper_metrics

from .comparison import SCORES

UNIT = {'iae': 'deg s', 'mae': 'deg', 'rmse': 'deg'}


def _pm(ci, digits=2):
    return f"{ci['mean']:.{digits}f} ± {ci['half']:.{digits}f}"


def _table(head, rows):
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    lines += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def cost_table(summary, gains=None):
    """Return the cost table: both scores, the noise-free cost and × floor."""
    has_floor = bool(summary.get('floor'))
    head = ['controller', 'J measured [deg s]', 'J true attitude [deg s]',
            'J noise-free [deg s]']
    if has_floor:
        head += ['× floor, measured [-]', '× floor, true [-]', '× floor, noise-free [-]']
    if gains:
        head.append('gains')
    rows = []
    for v, s in summary['variants'].items():
        row = [LABELS.get(v, v), _pm(s['cost']['measured']), _pm(s['cost']['true']),
               f"{s['cost']['noise_free']:.2f}"]
        if has_floor:
            xf = s['x_floor']
            row += [_pm(xf['measured'], 3), _pm(xf['true'], 3), f"{xf['noise_free']:.3f}"]
        if gains:
            row.append(gains.get(v, ''))
        rows.append(row)
    return _table(head, rows)


def axis_table(summary, score):
    """Return IAE [deg s], MAE [deg], RMSE [deg] per axis on one score (mean ± CI)."""
    head = ['controller'] + [f'{a} {m.upper()} [{UNIT[m]}]' for a in AXES for m in METRICS]
    rows = [[LABELS.get(v, v)] + [_pm(s['axes'][score][a][m], 3) for a in AXES for m in METRICS]
            for v, s in summary['variants'].items()]
    return _table(head, rows)


def paper_table():
    """Return the paper's Table 5 (HIL test) with units."""
    head = ['controller (paper, HIL)'] + [f'{a} {m.upper()} [{UNIT[m]}]'
                                          for a in AXES for m in METRICS]
    rows = []
    for v in FUZZY_VARIANTS:
        pm = paper_metrics(v)
        rows.append([LABELS[v]] + [f'{pm[a][m]:.2f}' for a in AXES for m in METRICS])
    return _table(head, rows)


def paired_table(summary, score):
    """Return every pair on one score: mean difference (CI), Wilcoxon p, wins/seeds, verdict."""
    head = ['A', 'B', 'mean J(A) − J(B) [deg s] (95 % CI)', 'Wilcoxon p [-]',
            'A lower on [seeds]', 'verdict (p < 0.05)']
    rows = []
    for r in summary['paired'][score]:
        d = r['diff']
        verdict = 'not distinguishable'
        if r['separated']:
            verdict = f"{r['a'] if r['better'] == 'a' else r['b']} better"
        rows.append([r['a'], r['b'], f"{d['mean']:+.3f} [{d['low']:+.3f}, {d['high']:+.3f}]",
                     f"{r['p']:.2g}", f"{r['wins']}/{r['seeds']}", verdict])
    return _table(head, rows)


def floor_table(floor):
    """Return the floor of the scenario + stand (an upper bound on the true floor)."""
    head = ['scenario', 'floor J true attitude [deg s]', 'floor J measured [deg s]',
            'floor J noise-free [deg s]', 'method']
    row = [floor['scenario'], f"{floor['true']:.3f}", _pm(floor['measured']),
           f"{floor['noise_free']:.3f}", floor['method']]
    return _table(head, [row])


def markdown(summary, gains=None):
    """Return every table of a comparison summary as Markdown sections."""
    n = next(iter(summary['variants'].values()))['cost']['measured']['n']
    md = [f'### Cost (Eq. 38) over {n} held-out noise seeds: mean ± 95 % CI', '',
          cost_table(summary, gains), '']
    if summary.get('floor'):
        md += ['### The floor', '', floor_table(summary['floor']), '',
               summary['floor']['note'], '']
    for score in SCORES:
        md += [f'### Per axis, {score} attitude: mean ± 95 % CI', '', axis_table(summary, score),
               '']
    md += ['### Paper Table 5 (HIL test), for comparison', '', paper_table(), '']
    for score in SCORES:
        md += [f'### Paired differences, {score} attitude (same seeds; Wilcoxon signed-rank)',
               '', paired_table(summary, score), '']
    return '\n'.join(md)
