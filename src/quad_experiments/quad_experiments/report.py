"""
The Table 5 analog: IAE, MAE, RMSE per axis per variant, and the change against it2_fopid.

The paper's own Table 5 and the percentages its text reports stand beside ours; whether our
simulation reproduces the paper's ordering is reported as found, not forced.
"""
import json
from pathlib import Path

AXES = ('roll', 'pitch', 'yaw')
METRICS = ('iae', 'mae', 'rmse')
BASELINE = 'it2_fopid'
FUZZY_VARIANTS = ('it2_fopid', 'it2_nl_fopid', 'adaptive_it2_fopid', 'adaptive_it2_nl_fopid')
ALL_VARIANTS = FUZZY_VARIANTS + ('pid',)
LABELS = {
    'it2_fopid': 'IT2-FLC+FOPID',
    'it2_nl_fopid': 'IT2-FLC+Nonlinear FOPID',
    'adaptive_it2_fopid': 'Adaptive IT2-FLC+FOPID',
    'adaptive_it2_nl_fopid': 'Adaptive IT2-FLC+Nonlinear FOPID',
    'pid': 'PID baseline (not in the paper)',
}
UNITS = {'iae': 'deg s', 'mae': 'deg', 'rmse': 'deg'}

# Table 5 of the paper (HIL test), axis -> (IAE, MAE, RMSE).
PAPER_TABLE5 = {
    'it2_fopid': {'roll': (101.38, 14.93, 5.22), 'pitch': (37.60, 15.00, 3.43),
                  'yaw': (1.69, 0.64, 0.18)},
    'it2_nl_fopid': {'roll': (45.56, 14.90, 3.09), 'pitch': (23.57, 15.02, 2.81),
                     'yaw': (1.05, 0.34, 0.11)},
    'adaptive_it2_fopid': {'roll': (66.317, 14.97, 4.32), 'pitch': (26.23, 15.05, 3.14),
                           'yaw': (1.26, 0.36, 0.14)},
    'adaptive_it2_nl_fopid': {'roll': (33.24, 14.90, 2.86), 'pitch': (18.87, 15.02, 2.76),
                              'yaw': (0.43, 0.1, 0.04)},
}
# The IAE changes the paper's text reports against IT2-FLC+FOPID [%].
PAPER_TEXT_IAE_CHANGE = {
    'it2_nl_fopid': {'roll': -55.08, 'pitch': -37.36, 'yaw': -37.87},
    'adaptive_it2_fopid': {'roll': -34.62, 'pitch': -30.27, 'yaw': -25.44},
    'adaptive_it2_nl_fopid': {'roll': -67.16, 'pitch': -49.77, 'yaw': -74.56},
}


def percent_change(value, base):
    """Return 100 (value - base) / base, or None when the base is zero."""
    return None if base == 0 else 100.0 * (value - base) / base


def paper_metrics(variant):
    """Return {axis: {iae, mae, rmse}} of the paper's Table 5 for a fuzzy variant."""
    table = PAPER_TABLE5[variant]
    return {axis: dict(zip(METRICS, table[axis])) for axis in AXES}


def changes(results, base=BASELINE):
    """Return {variant: {axis: {metric: % change vs base}}} for every variant but the base."""
    out = {}
    for variant, axes in results.items():
        if variant == base or base not in results:
            continue
        out[variant] = {axis: {m: percent_change(axes[axis][m], results[base][axis][m])
                               for m in METRICS} for axis in AXES}
    return out


def _fmt(x, digits=2):
    return 'n/a' if x is None else f'{x:.{digits}f}'


def table_text(results, title='simulated stand, lockstep graph', with_paper=True):
    """
    Return the Table 5 analog as fixed-width text with units (ours, then the paper's).

    with_paper False (a scenario other than the paper's pulse test): ours and the change against
    it2_fopid only, without the paper's columns, which belong to its pulse test.
    """
    ours = changes(results)
    paper = changes({v: paper_metrics(v) for v in FUZZY_VARIANTS})
    lines = []
    head = f"{'controller':<34}" + ''.join(
        f'{axis + " " + m.upper() + " [" + UNITS[m] + "]":>20}' for axis in AXES for m in METRICS)
    lines += [f'Ours ({title}):', head]
    for variant in [v for v in ALL_VARIANTS if v in results]:
        lines.append(f'{LABELS[variant]:<34}' + ''.join(
            f'{results[variant][axis][m]:>20.3f}' for axis in AXES for m in METRICS))
    if not with_paper:
        return '\n'.join(lines + ['', _ours_changes(ours)])
    lines += ['', 'Paper Table 5 (HIL test):', head]
    for variant in FUZZY_VARIANTS:
        pm = paper_metrics(variant)
        lines.append(f'{LABELS[variant]:<34}' + ''.join(
            f'{pm[axis][m]:>20.2f}' for axis in AXES for m in METRICS))
    lines += ['', f'Change against {LABELS[BASELINE]} [%] of IAE [deg s] and RMSE [deg]  '
              '(ours | paper Table 5 | paper text):']
    lines.append(f"{'controller':<34}" + ''.join(f'{axis + " IAE":>24}' for axis in AXES)
                 + ''.join(f'{axis + " RMSE":>16}' for axis in AXES))
    for variant in [v for v in ALL_VARIANTS if v in ours]:
        cells = []
        for axis in AXES:
            text = PAPER_TEXT_IAE_CHANGE.get(variant, {}).get(axis)
            table = paper.get(variant, {}).get(axis, {}).get('iae')
            cells.append(f"{_fmt(ours[variant][axis]['iae'], 1)}|{_fmt(table, 1)}|"
                         f'{_fmt(text, 1)}')
        rmse = [f"{_fmt(ours[variant][axis]['rmse'], 1)}|"
                f"{_fmt(paper.get(variant, {}).get(axis, {}).get('rmse'), 1)}" for axis in AXES]
        lines.append(f'{LABELS[variant]:<34}' + ''.join(f'{c:>24}' for c in cells)
                     + ''.join(f'{c:>16}' for c in rmse))
    return '\n'.join(lines)


def _ours_changes(ours):
    """Return the change against the baseline [%] of IAE and RMSE, ours only."""
    lines = [f'Change against {LABELS[BASELINE]} [%] of IAE [deg s] and RMSE [deg]:',
             f"{'controller':<34}" + ''.join(f'{axis + " " + m:>14}' for m in ('IAE', 'RMSE')
                                             for axis in AXES)]
    for variant in [v for v in ALL_VARIANTS if v in ours]:
        lines.append(f'{LABELS[variant]:<34}' + ''.join(
            f'{_fmt(ours[variant][axis][m], 1):>14}' for m in ('iae', 'rmse') for axis in AXES))
    return '\n'.join(lines)


def ordering_findings(results):
    """Return sentences on whether our runs reproduce the paper's ordering, per axis."""
    ours = changes(results)
    found = []
    for axis in AXES:
        if not all(v in ours for v in FUZZY_VARIANTS[1:]):
            break
        iae = {v: results[v][axis]['iae'] for v in FUZZY_VARIANTS}
        order = sorted(iae, key=iae.get)
        paper_order = sorted(FUZZY_VARIANTS, key=lambda v: PAPER_TABLE5[v][axis][0])
        same = order == paper_order
        found.append(f"{axis}: our IAE ordering (best first) is {', '.join(order)}; the paper's "
                     f"is {', '.join(paper_order)} - {'the same' if same else 'different'}.")
    return found


def write_json(path, results, settings, paper=True):
    """
    Write report.json: variants.<name>.<axis>.{iae,mae,rmse}, changes, paper, settings.

    paper False leaves out the paper's Table 5 and text changes (another scenario).
    """
    doc = {
        'variants': results,
        'change_vs_it2_fopid_percent': changes(results),
        'units': UNITS,
        'settings': settings,
    }
    if paper:
        doc['paper_table5'] = {v: paper_metrics(v) for v in FUZZY_VARIANTS}
        doc['paper_text_iae_change_percent'] = PAPER_TEXT_IAE_CHANGE
    Path(path).write_text(json.dumps(doc, indent=2, sort_keys=True) + '\n')
    return doc
