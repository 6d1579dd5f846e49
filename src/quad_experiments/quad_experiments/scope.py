"""
The scope study: every variant on every suite member, and what each mechanism adds.

DESIGN §6 "Scope and attribution": an ordering is stated per scenario and stand, never as one
verdict. `run` flies each variant's gains (config/tuned, else its preset) and, for every set
with an adaptation or a nonlinear gain, the same set with it switched off (attribution.cuts),
on the same held-out noise seeds on each member of the training and of the validation suite
(suites.load_members), through the batch kernels (seed_study). Per member it gives the
comparison summary (mean ± 95 % CI, paired Wilcoxon; comparison.summarise), the ordering as the
paired tests state it, the paper's ordering pair by pair (reproduced / reversed / not
distinguishable), the attribution (J(set) - J(set, mechanism off): paired CI, p), the cut of
each variant against it2_fopid per axis beside the paper's Table 5, and the floor's bound on any
cut where the floor of that member is cached (quad_experiments.floor; computing one takes
minutes, so the study never does). Pure but for reading config/.
"""
import sys
import time

import numpy as np

from quad_experiments.report import (AXES, BASELINE, FUZZY_VARIANTS, PAPER_TABLE5,
                                     PAPER_TEXT_IAE_CHANGE)

from . import attribution, comparison, seed_study, stats, suites
from . import episode_metrics as em
from . import floor as floor_mod
from .gains import gains

PAPER_ORDER = tuple(sorted(
    FUZZY_VARIANTS, key=lambda v: sum(PAPER_TABLE5[v][a][0] for a in AXES)))


def paper_cut(variant, axis=None):
    """Return the paper's Table 5 IAE change of `variant` against it2_fopid [%] (axis or sum)."""
    def iae(v):
        return (PAPER_TABLE5[v][axis][0] if axis else sum(PAPER_TABLE5[v][a][0] for a in AXES))
    return 100.0 * (iae(variant) - iae(BASELINE)) / iae(BASELINE)


def flown_sets(variants, with_attribution=True):
    """Return ({key: (variant, params)}, {variant: gains source}) of the sets the study flies."""
    sets, sources = {}, {}
    for v in variants:
        params, path, tuned = gains(v)
        sets[v] = (v, params)
        sources[v] = {'file': str(path), 'tuned': tuned}
        if with_attribution:
            for cut, p in attribution.cuts(v, params).items():
                sets[attribution.cut_key(v, cut)] = (v, p)
    return sets, sources


def _paired_ci(a, b):
    row = stats.paired(a, b)
    return {k: row[k] for k in ('diff', 'p', 'wins', 'losses', 'ties', 'seeds', 'separated',
                                'better')}


def member_attribution(results):
    """Return [{set, cut, what, cost: paired(J set, J cut), axes: {axis: paired IAE}}]."""
    rows = []
    for key in results:
        if '/' not in key:
            continue
        variant, cut = key.split('/')
        full, off = results[variant], results[key]
        axes = {a: _paired_ci(full['metrics'][:, em.MEASURED, em.IAE, j],
                              off['metrics'][:, em.MEASURED, em.IAE, j])
                for j, a in enumerate(AXES)}
        rows.append({'set': variant, 'cut': cut, 'what': attribution.CUTS[cut],
                     'cost': _paired_ci(full['J'], off['J']), 'axes': axes})
    return rows


def member_cuts(results, floor=None):
    """
    Return {variant: {axis: {...}, 'cost': {...}}}: the cut against it2_fopid per axis [%].

    cut = 100 mean(IAE_v - IAE_base) / mean(IAE_base) over the seeds (paired), with its 95 %
    half width; beside it the paper's Table 5 and text figures, and on the cost the floor's
    bound: 100 (floor - J_base) / J_base, the largest cut any controller could reach there.
    """
    if BASELINE not in results:
        return {}
    base = results[BASELINE]
    out = {}
    for v, res in results.items():
        if v == BASELINE or '/' in v:
            continue
        row = {}
        for j, a in enumerate(AXES):
            b = base['metrics'][:, em.MEASURED, em.IAE, j]
            d = stats.mean_ci(res['metrics'][:, em.MEASURED, em.IAE, j] - b)
            m = float(np.mean(b))
            row[a] = {'ours': 100.0 * d['mean'] / m if m else None,
                      'half': 100.0 * d['half'] / m if m else None,
                      'paper_table5': paper_cut(v, a) if v in PAPER_TABLE5 else None,
                      'paper_text': PAPER_TEXT_IAE_CHANGE.get(v, {}).get(a)}
        d = stats.mean_ci(res['J'] - base['J'])
        m = float(np.mean(base['J']))
        row['cost'] = {'ours': 100.0 * d['mean'] / m, 'half': 100.0 * d['half'] / m,
                       'paper_table5': paper_cut(v) if v in PAPER_TABLE5 else None}
        if floor:
            row['cost']['floor_bound'] = 100.0 * (floor['measured']['mean'] - m) / m
        out[v] = row
    return out


def ordering(summary, score='measured'):
    """Return the variants best first as the paired tests state it: 'a < b ≈ c' ..."""
    variants = summary['variants']
    order = sorted(variants, key=lambda v: variants[v]['cost'][score]['mean'])
    text = order[0]
    for a, b in zip(order, order[1:]):
        row = comparison.find_pair(summary, score, a, b)
        text += (' < ' if row['separated'] and row['better'] == 'a' else ' ≈ ') + b
    return {'order': order, 'text': text}


def paper_verdicts(summary, score='measured'):
    """Return [{a, b, verdict, p}] for each neighbour pair of the paper's order on one member."""
    present = [v for v in PAPER_ORDER if v in summary['variants']]
    out = []
    for a, b in zip(present, present[1:]):
        row = comparison.find_pair(summary, score, a, b)
        verdict = 'not distinguishable'
        if row['separated']:
            verdict = 'reproduced' if row['better'] == 'a' else 'reversed'
        out.append({'a': a, 'b': b, 'verdict': verdict, 'p': row['p'],
                    'diff': row['diff']['mean'], 'half': row['diff']['half']})
    return out


def cached_floor(study, seeds):
    """Return the member's floor where it is cached (config/floor, results/cache/floor) or None."""
    return floor_mod.floor(study.scenario, study.params, seeds, only_cached=True)


def run_member(member, sets, seeds, with_floor=True):
    """Fly every set on one member; return its record (summary, ordering, attribution, cuts)."""
    study = seed_study.SeedStudy(member.scenario, member.plant_params, seeds)
    results = {key: study.run(v, p) for key, (v, p) in sets.items()}
    fl = cached_floor(study, seeds) if with_floor else None
    main = {k: r for k, r in results.items() if '/' not in k}
    summary = comparison.summarise(main, fl)
    for s in summary['variants'].values():
        s.pop('per_seed', None)
    return {'label': member.label, 'group': member.group, 'scenario': member.scenario,
            'plant': member.plant_name, 'summary': summary, 'ordering': ordering(summary),
            'ordering_true': ordering(summary, 'true'), 'paper': paper_verdicts(summary),
            'attribution': member_attribution(results), 'cuts': member_cuts(main, fl),
            'floor': None if fl is None else {k: fl[k] for k in ('true', 'noise_free',
                                                                 'measured', 'method')}}


def run(variants, n_seeds=seed_study.DEFAULT_SEEDS, first_seed=seed_study.HELD_OUT_FIRST,
        plant_file=None, groups=suites.GROUPS, with_attribution=True, with_floor=True,
        progress=sys.stderr):
    """Return the scope study: {'members': [...], 'suites', 'settings', 'findings'}."""
    seeds = seed_study.held_out_seeds(n_seeds, first_seed)
    base = seed_study.plant_file_params(plant_file)
    members, identity = suites.load_members(base, groups)
    sets, sources = flown_sets(variants, with_attribution)
    start = time.monotonic()
    out = []
    for i, m in enumerate(members, 1):
        out.append(run_member(m, sets, seeds, with_floor))
        progress.write(f'[scope {i}/{len(members)}] {m.group:<10} {m.label:<28} {len(sets)} sets '
                       f'x {len(seeds)} seeds, {time.monotonic() - start:5.1f} s\n')
        progress.flush()
    doc = {'members': out, 'suites': identity,
           'settings': {'seeds': seeds, 'sets': list(sets), 'gains': sources,
                        'plant_params': str(plant_file or 'config/plant_sim.yaml'),
                        'wall_time_s': round(time.monotonic() - start, 2)}}
    from . import scope_report
    doc['findings'] = scope_report.findings(doc)
    return doc
