"""
The table of a tuning study's results, from the summaries the tuner wrote (nothing is flown).

``python -m quad_experiments.tuned_table``               the table of config/tuned
``python -m quad_experiments.tuned_table --dir DIR``     of any study's output folder

Per variant: GWO iterations x runs, the start it was given (PID-equivalent or nested point) and
its cost, GWO's best, the chosen set's training cost and where it came from, the held-out mean
and CI, the gap, every rejected candidate grouped by reason, the wall time; then the command,
code commit, suites and machine. docs/tuning.md shows it for the suite study of e7101ed.
"""
import argparse
import json
from pathlib import Path
import sys

from quad_attitude_control.paths import config_dir

from . import report

ORDER = ('pid', 'it2_fopid', 'it2_nl_fopid', 'adaptive_it2_fopid', 'adaptive_it2_nl_fopid')


def _reason_kinds(rejected):
    kinds = {}
    for r in rejected:
        for why in r.get('reasons', []):
            member, _, text = why.partition(': ')
            if not text:                     # not a member's: the gamma = 0 check
                member, text = 'gamma = 0 better on the 10-minute flight', ''
            member = member.replace('validation ', '')
            kind = ('limit cycle' if 'limit cycle' in text else 'windup' if 'winds up' in text
                    else 'stop' if 'stop' in text
                    else 'settle' if 'settle' in text else text.split(' (')[0])
            kinds.setdefault(f'{member} {kind}'.strip(), set()).add(r['source'])
    return ', '.join(f'{k} ({len(v)})' for k, v in sorted(kinds.items()))


def collect(folder=None):
    """Return the table data of a study folder (default config/tuned), per variant."""
    tuned = Path(folder) if folder else config_dir() / 'tuned'
    study = json.loads((tuned / 'summary.json').read_text())
    rows = []
    for v in ORDER:
        path = tuned / f'{v}.summary.json'
        if not path.is_file():
            continue
        s = json.loads(path.read_text())
        held = s.get('heldout') or {}
        rows.append({
            'variant': v, 'iterations': s['iterations'], 'runs': s.get('runs_requested'),
            'gwo_best': min(r['best_cost'] for r in s['runs']),
            'start': (s.get('nested') or {}).get('cost'),
            'start_from': (s.get('nested') or {}).get('source'),
            'chosen': s['chosen'].get('train_cost'), 'chosen_from': s['chosen'].get('source'),
            'heldout_mean': held.get('mean'), 'heldout_ci': held.get('ci95_half'),
            'gap_pct': held.get('gap_pct'),
            'rejected': len(s.get('rejected') or []),
            'reasons': _reason_kinds(s.get('rejected') or []),
            'wall_s': s.get('total_wall_time_s'), 'load': s.get('load_average'),
            'commit': s.get('code_commit')})
    return {'command': study.get('command'), 'code_commit': study.get('code_commit'),
            'suite': (study.get('suite') or {}).get('name'),
            'suite_sha256': (study.get('suite') or {}).get('sha256'),
            'validation_suite': (study.get('validation_suite') or {}).get('name'),
            'machine': study.get('machine'), 'rows': rows}


def _f(x, digits=2):
    return '–' if x is None else f'{x:.{digits}f}'


def _machine(m):
    if not m:
        return 'machine not recorded'
    load = '/'.join(f'{x:.1f}' for x in m.get('load_average', []))
    return f"{m.get('cores')} cores, {m.get('cpu')}, load average {load} as the study recorded it"


def markdown(data):
    """Return the table (Markdown) of collect()'s record, with its provenance line."""
    head = ('| variant | GWO iterations × runs | started from (cost) | GWO best | chosen '
            '(training) | held-out mean ± 95 % CI (30 seeds) | gap | candidates rejected: '
            'why (how many) | wall time |')
    lines = [head, '|' + '---|' * 9]
    for r in data['rows']:
        start = ('–' if r['start'] is None else
                 f"{r['start_from'].replace(' of this study', '')} ({_f(r['start'])})")
        lines.append(
            f"| {report.LABELS.get(r['variant'], r['variant'])} | {r['iterations']} × "
            f"{r['runs']} | {start} | {_f(r['gwo_best'])} | {_f(r['chosen'])} "
            f"({r['chosen_from']}) | {_f(r['heldout_mean'])} ± {_f(r['heldout_ci'], 3)} | "
            f"{_f(r['gap_pct'])} % | {r['rejected']}: {r['reasons'] or '–'} | "
            f"{_f(r['wall_s'], 0)} s |")
    su = data['suite_sha256'] or ''
    lines.append('')
    lines.append(f"Produced by `{data['command']}` at code {str(data['code_commit'])[:12]}, "
                 f"trained on suite {data['suite']} (sha256 {su[:12]}), accepted on "
                 f"{data['validation_suite']}; costs [deg·s], Eq. (38), summed over the "
                 f"suite's members (mean over the seeds); {_machine(data['machine'])}.")
    return '\n'.join(lines)


def main(argv=None):
    """Print the table of a study folder (default config/tuned)."""
    p = argparse.ArgumentParser(prog='python -m quad_experiments.tuned_table',
                                description=__doc__.strip().splitlines()[0])
    p.add_argument('--dir', default=None, help='a study folder (default: config/tuned)')
    args = p.parse_args(argv)
    try:
        data = collect(args.dir)
    except FileNotFoundError as exc:
        print(f'tuned_table: {exc.filename} is missing: not a study folder.', file=sys.stderr)
        return 2
    print(markdown(data))
    return 0


if __name__ == '__main__':
    sys.exit(main())
