"""
`python -m quad_experiments.retunes STUDY STUDY ...`: how stable an ordering is across re-tunes.

Each STUDY is a tuning output folder (`python -m quad_tuning.tune --out DIR --seed N`: one
<variant>.yaml per variant, summary.json). Every study's sets fly the same held-out noise seeds
on every member of the training and of the validation suite (suites.load_members, batch
kernels), so the studies differ only in their gains. The held-out cost of a set on a group is
the sum over the group's members of Eq. (38) per seed [deg s] (the training group: the tuner's
own objective on seeds it never saw). Per group it reports each study's ordering (neighbours
separated by the paired Wilcoxon test, p < 0.05, else ≈), each variant's mean, min, max and
spread (max − min) of its held-out cost over the studies, how often each variant ranks first,
and whether every study gives the same ordering. The tuner's own held-out figure
(summary.json: variants.<v>.heldout) stands beside it. Writes retunes.json and retunes.md
(default results/retunes/).
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

from quad_attitude_control.paths import results_dir
from quad_experiments.report import ALL_VARIANTS
from quad_tuning.outputs import load_parameter_file

from . import seed_study, stats, suites


def study_sets(folder, variants=ALL_VARIANTS):
    """Return ({variant: params}, summary.json or {}) of a tuning output folder."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f'{folder} is not a folder; give tuning outputs '
                                '(python -m quad_tuning.tune --out DIR).')
    sets = {v: load_parameter_file(folder / f'{v}.yaml') for v in variants
            if (folder / f'{v}.yaml').is_file()}
    summary = folder / 'summary.json'
    return sets, (json.loads(summary.read_text()) if summary.is_file() else {})


def fly(studies, members, seeds, progress=sys.stderr):
    """Return {study: {variant: {group: per-seed held-out cost [S]}}} (sum over members)."""
    out = {name: {v: {} for v in sets} for name, sets in studies.items()}
    for i, m in enumerate(members, 1):
        study = seed_study.SeedStudy(m.scenario, m.plant_params, seeds)
        for name, sets in studies.items():
            for v, params in sets.items():
                J = study.run(v, params)['J']
                acc = out[name][v]
                acc[m.group] = acc.get(m.group, 0.0) + J
        progress.write(f'[retunes {i}/{len(members)}] {m.label}\n')
        progress.flush()
    return out


def ordering(costs):
    """Return {'order', 'text'}: variants by mean cost, ' < ' where paired-separated, else ≈."""
    order = sorted(costs, key=lambda v: float(np.mean(costs[v])))
    text = order[0] if order else ''
    for a, b in zip(order, order[1:]):
        row = stats.paired(costs[a], costs[b])
        text += (' < ' if row['separated'] and row['better'] == 'a' else ' ≈ ') + b
    return {'order': order, 'text': text}


def spread(flown, group):
    """Return {variant: {mean, min, max, spread, per_study, first}} of held-out means."""
    names = list(flown)
    variants = sorted({v for n in names for v in flown[n] if group in flown[n][v]})
    out = {}
    for v in variants:
        means = {n: float(np.mean(flown[n][v][group])) for n in names if v in flown[n]}
        vals = np.array(list(means.values()))
        out[v] = {'per_study': means, 'mean': float(vals.mean()), 'min': float(vals.min()),
                  'max': float(vals.max()), 'spread': float(vals.max() - vals.min()),
                  'first': 0}
    for n in names:
        costs = {v: flown[n][v][group] for v in flown[n] if group in flown[n][v]}
        if costs:
            out[ordering(costs)['order'][0]]['first'] += 1
    return out


def run(folders, n_seeds=seed_study.DEFAULT_SEEDS, first_seed=seed_study.HELD_OUT_FIRST,
        plant_file=None, groups=suites.GROUPS, progress=sys.stderr):
    """Return the re-tune study of the tuning folders (see the module text)."""
    if len(folders) < 2:
        raise ValueError('retunes needs two or more tuning studies (three --seed runs).')
    seeds = seed_study.held_out_seeds(n_seeds, first_seed)
    base = seed_study.plant_file_params(plant_file)
    members, identity = suites.load_members(base, groups)
    studies, tuner = {}, {}
    for f in folders:
        sets, summary = study_sets(f)
        if not sets:
            raise ValueError(f'{f} holds no <variant>.yaml of {", ".join(ALL_VARIANTS)}.')
        studies[str(f)] = sets
        tuner[str(f)] = {'seed': summary.get('seed'), 'protocol': summary.get('protocol'),
                         'suite': summary.get('suite') or summary.get('scenario'),
                         'heldout': {v: (s.get('heldout') or {}).get('mean')
                                     for v, s in (summary.get('variants') or {}).items()}}
    flown = fly(studies, members, seeds, progress)
    by_group = {}
    for g in groups:
        orders = {n: ordering({v: c[g] for v, c in flown[n].items() if g in c})
                  for n in studies}
        texts = {o['text'] for o in orders.values()}
        by_group[g] = {'orderings': orders, 'same_ordering': len(texts) == 1,
                       'same_order_by_mean': len({tuple(o['order']) for o in
                                                  orders.values()}) == 1,
                       'variants': spread(flown, g),
                       'members': [m.label for m in members if m.group == g]}
    return {'studies': tuner, 'groups': by_group, 'suites': identity,
            'settings': {'seeds': seeds, 'plant_params': str(plant_file or
                                                             'config/plant_sim.yaml')}}


def _table(head, rows):
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    return '\n'.join(lines + ['| ' + ' | '.join(str(c) for c in r) + ' |' for r in rows])


def _trained_on(suite):
    """Name a study's training suite (its name and sha256) or scenario in one cell."""
    if isinstance(suite, dict):
        sha = suite.get('sha256')
        return f"suite {suite.get('name')}" + (f' (sha256 {sha[:12]})' if sha else '')
    return str(suite)


def markdown(doc):
    """Return the re-tune study as Markdown: per group the orderings and the spreads."""
    names = list(doc['studies'])
    n = len(doc['settings']['seeds'])
    md = [f'# Orderings across {len(names)} re-tunes ({n} held-out seeds, the same for all)', '']
    md += [_table(['study', 'GWO seed', 'protocol', 'trained on'],
                  [[s, d['seed'], d['protocol'], _trained_on(d['suite'])]
                   for s, d in doc['studies'].items()]),
           '']
    for g, d in doc['groups'].items():
        md += [f"## {g}: {len(d['members'])} members ({', '.join(d['members'])})", '',
               'Held-out cost = sum over the members of Eq. (38) [deg s], mean over the seeds.',
               '', _table(['study', 'ordering (paired, p < 0.05; ≈ not separated)'],
                          [[s, o['text']] for s, o in d['orderings'].items()]), '',
               f"Every study gives the same ordering: {'yes' if d['same_ordering'] else 'no'} "
               f"(by mean alone: {'yes' if d['same_order_by_mean'] else 'no'}).", '']
        head = (['variant'] + [f'{Path(s).name} [deg s]' for s in names]
                + ['mean [deg s]', 'min..max [deg s]', 'spread [deg s]', 'ranked first'])
        rows = [[v] + [f"{r['per_study'][s]:.2f}" if s in r['per_study'] else '–' for s in names]
                + [f"{r['mean']:.2f}", f"{r['min']:.2f}..{r['max']:.2f}", f"{r['spread']:.2f}",
                   f"{r['first']}/{len(names)}"] for v, r in d['variants'].items()]
        md += [_table(head, rows), '']
    # Columns by variant name: a merged summary.json lists its variants in another order.
    cols = [v for v in ALL_VARIANTS
            if any(v in d['heldout'] for d in doc['studies'].values())]
    tuner = [[s] + [f'{x:.2f}' if x is not None else '–'
                    for x in (d['heldout'].get(v) for v in cols)]
             for s, d in doc['studies'].items()]
    if cols:
        md += ["The tuner's own held-out figure (summary.json variants.<v>.heldout.mean "
               '[deg s], on its training scenario or suite):', '',
               _table(['study'] + cols, tuner), '']
    return '\n'.join(md)


def parse_args(argv):
    """Parse the re-tune reader's options."""
    p = argparse.ArgumentParser(prog='python -m quad_experiments.retunes',
                                description=__doc__.strip().splitlines()[0])
    p.add_argument('studies', nargs='+', type=Path,
                   help='tuning output folders (results/tuning/<...>), two or more')
    p.add_argument('--seeds', type=int, default=seed_study.DEFAULT_SEEDS)
    p.add_argument('--first-seed', type=int, default=seed_study.HELD_OUT_FIRST)
    p.add_argument('--plant-params', type=Path, default=None)
    p.add_argument('--out', type=Path, default=None, help='default: results/retunes')
    return p.parse_args(argv)


def main(argv=None):
    """Fly every study's sets, write retunes.json and retunes.md, print the tables."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        doc = run(args.studies, args.seeds, args.first_seed, args.plant_params)
    except (ValueError, FileNotFoundError) as exc:
        print(f'retunes: {exc}', file=sys.stderr)
        return 2
    out = args.out or results_dir() / 'retunes'
    out.mkdir(parents=True, exist_ok=True)
    (out / 'retunes.json').write_text(json.dumps(doc, indent=2, sort_keys=True) + '\n')
    text = markdown(doc)
    (out / 'retunes.md').write_text(text)
    print(text)
    print(f"Wrote {out / 'retunes.md'} and {out / 'retunes.json'}.")
    return 0


if __name__ == '__main__':
    sys.exit(main())
