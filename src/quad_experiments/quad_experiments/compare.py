"""
`python -m quad_experiments.compare`: every variant over held-out noise seeds (DESIGN §6).

Each variant's gains (config/tuned/, else its preset) fly the scenario once per held-out seed
(1000.., never used by the tuner) through the batch evaluator's kernels
(quad_experiments.episode_metrics): mean ± 95 % CI of the cost and of IAE/MAE/RMSE per axis on the
measured signal and on the true attitude, the noise-free cost, the floor and × floor, and the
paired Wilcoxon signed-rank test between every pair of variants: the Table 5 analog on
`--scenario`. Then the scope study (quad_experiments.scope): the same on every member of the
training and of the validation suite, reported per group with the ordering each paired test
states, what each mechanism adds (the same set with γ = 0, and as the linear FOPID of the same
parameters) and each cut per axis beside the paper's (`--no-scope` skips it). Writes
compare.json and compare.md (default results/compare/) and prints the tables and findings.
"""
import argparse
import json
import sys
import time
from pathlib import Path

from quad_attitude_control.paths import results_dir
from quad_experiments import report
from quad_plant_sim import inputs
from quad_scenarios.scenario import ScenarioError, load_scenario

from . import comparison, findings, scope, scope_report, seed_study, tables
from . import floor as floor_mod
from .gains import gains


def run(scenario='pulse', variants=report.ALL_VARIANTS, n_seeds=seed_study.DEFAULT_SEEDS,
        first_seed=seed_study.HELD_OUT_FIRST, plant_file=None, with_floor=True,
        progress=sys.stderr, with_scope=True):
    """
    Return the comparison: {'summary', 'findings', 'settings', 'scope'}.

    summary (comparison.summarise) is `scenario` on the stand of `plant_file`: the Table 5
    analog. scope (scope.run, unless with_scope is False) is every variant and its
    mechanism-off sets on every member of the training and validation suites.
    """
    seeds = seed_study.held_out_seeds(n_seeds, first_seed)
    study = seed_study.SeedStudy(scenario, seed_study.plant_file_params(plant_file), seeds)
    start = time.monotonic()
    studies, sources = {}, {}
    for i, variant in enumerate(variants, 1):
        params, path, tuned = gains(variant)
        studies[variant] = study.run(variant, params)
        sources[variant] = {'file': str(path), 'tuned': tuned}
        progress.write(f'[{i}/{len(variants)}] {variant:<24} {len(seeds)} seeds + noise-free in '
                       f'{time.monotonic() - start:5.1f} s\n')
        progress.flush()
    fl = None
    if with_floor:
        fl = floor_mod.floor(study.scenario, study.params, seeds, progress=progress)
    summary = comparison.summarise(studies, fl)
    settings = {'scenario': study.scenario.name, 'seeds': seeds,
                'seed_range': f'{seeds[0]}..{seeds[-1]} (held out: the tuner uses seeds '
                              f'< {seed_study.HELD_OUT_FIRST})',
                'plant_params': str(plant_file or 'config/plant_sim.yaml'),
                'noise': study.noisy, 'gains': sources,
                'evaluator': 'batch kernels (experiments.episode_metrics)'}
    where = f"{study.scenario.name} on {settings['plant_params']}"
    result = {'summary': summary, 'findings': findings.findings(summary, scope=where),
              'settings': settings, 'scope': None}
    if with_scope:
        result['scope'] = scope.run(variants, n_seeds, first_seed, plant_file,
                                    with_floor=with_floor, progress=progress)
    return result


def gains_labels(result):
    """Return {variant: 'tuned' | 'preset'} of a comparison's gains."""
    return {v: 'tuned' if s['tuned'] else 'preset'
            for v, s in result['settings']['gains'].items()}


def markdown(result):
    """Return the comparison as Markdown: the tables, then the findings."""
    md = [tables.markdown(result['summary'], gains_labels(result)), '### Findings (paired tests)',
          '']
    md += [f'- {f}' for f in result['findings']]
    if result.get('scope'):
        md += ['', scope_report.markdown(result['scope'])]
    return '\n'.join(md) + '\n'


def write(out, result):
    """Write compare.json and compare.md into `out`; return their paths."""
    out.mkdir(parents=True, exist_ok=True)
    js, md = out / 'compare.json', out / 'compare.md'
    js.write_text(json.dumps(result, indent=2, sort_keys=True, default=str) + '\n')
    md.write_text(f"# Comparison on {result['settings']['scenario']} "
                  f"({len(result['settings']['seeds'])} held-out seeds)\n\n" + markdown(result))
    return js, md


def doc_inputs():
    """Return the files the docs' floor block depends on (their sha256 is checked)."""
    from quad_attitude_control.paths import config_dir
    config = config_dir()
    return (sorted((config / 'tuned').glob('*.yaml')) + sorted((config / 'floor').glob('*.npz'))
            + [config / 'plant_sim.yaml', config / 'scenarios' / 'pulse.yaml'])


def doc_data(result):
    """Return what the docs' floor block shows: the floor and each variant's x floor."""
    from . import doc_tables
    fl = result['summary']['floor']
    return {'scenario': result['settings']['scenario'], 'seeds': len(result['settings']['seeds']),
            'commit': doc_tables.commit(),
            'floor': {'true': fl['true'], 'noise_free': fl['noise_free'],
                      'measured': fl['measured']['mean'], 'measured_half': fl['measured']['half']},
            'x_floor': {v: {'noise_free': s['x_floor']['noise_free'],
                            'true': s['x_floor']['true']['mean'],
                            'measured': s['x_floor']['measured']['mean']}
                        for v, s in result['summary']['variants'].items()}}


def doc_blocks(data):
    """Return {'experiments.md': {'floor': Markdown}} from doc_data's record."""
    fl = data['floor']
    xf = {v: data['x_floor'][v] for v in report.ALL_VARIANTS if v in data['x_floor']}
    lines = [f"On `{data['scenario']}` with the default stand, commit {data['commit'][:12]}: "
             f"floor {fl['true']:.2f} deg s on the true attitude, {fl['noise_free']:.2f} deg s "
             f"noise-free, {fl['measured']:.2f} ± {fl['measured_half']:.2f} deg s measured "
             f"({data['seeds']} held-out seeds). The gains of config/tuned as × this floor:", '',
             '| variant | × floor noise-free [-] | × floor true attitude [-] | '
             '× floor measured [-] |', '|---|---|---|---|']
    lines += [f"| {v} | {x['noise_free']:.3f} | {x['true']:.3f} | {x['measured']:.3f} |"
              for v, x in xf.items()]
    nf = [x['noise_free'] for x in xf.values()]
    tr = [x['true'] for x in xf.values()]
    lines += ['', f'Range: {min(nf):.2f}–{max(nf):.2f} × noise-free, {min(tr):.2f}–{max(tr):.2f} '
                  '× on the true attitude.']
    return {'experiments.md': {'floor': '\n'.join(lines)}}


def parse_args(argv):
    """Parse the comparison's options."""
    parser = argparse.ArgumentParser(prog='python -m quad_experiments.compare',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--scenario', default='pulse')
    parser.add_argument('--variants', default=','.join(report.ALL_VARIANTS))
    parser.add_argument('--seeds', type=int, default=seed_study.DEFAULT_SEEDS,
                        help='number of held-out noise seeds (>= 2; DESIGN asks >= 30)')
    parser.add_argument('--first-seed', type=int, default=seed_study.HELD_OUT_FIRST)
    parser.add_argument('--plant-params', type=Path, default=None,
                        help='plant_sim parameter file (default config/plant_sim.yaml; e.g. '
                             'config/plant_profiles/noisy.yaml)')
    parser.add_argument('--no-floor', action='store_true', help='skip the floor')
    parser.add_argument('--no-scope', action='store_true',
                        help='skip the suite members and the attribution (scope.run)')
    parser.add_argument('--out', type=Path, default=None, help='default: results/compare')
    parser.add_argument('--update-docs', action='store_true',
                        help="rewrite docs/experiments.md's generated floor block (the default "
                             'scenario, stand, variants and seeds only)')
    return parser.parse_args(argv)


def check_inputs(args):
    """Check the variants, scenario and plant file before anything flies (InputError)."""
    args.variants = inputs.variants(args.variants, minimum=2)
    try:
        load_scenario(args.scenario)
    except ScenarioError as exc:
        raise inputs.InputError(f'--scenario: {exc}') from None
    if args.plant_params is not None:
        inputs.plant_file(args.plant_params)
    if args.seeds < 2:
        raise inputs.InputError(f'--seeds must be 2 or more (30 recommended), got {args.seeds}.')
    if args.update_docs and (args.scenario != 'pulse' or args.plant_params or args.no_floor
                             or args.seeds != seed_study.DEFAULT_SEEDS
                             or args.first_seed != seed_study.HELD_OUT_FIRST
                             or list(args.variants) != list(report.ALL_VARIANTS)):
        raise inputs.InputError('--update-docs writes the documented run: pulse, the default '
                                'stand, every variant, the default seeds, with the floor.')
    return args


def main(argv=None):
    """Run the comparison, write it and print the tables and findings."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        check_inputs(args)
    except inputs.InputError as exc:
        return inputs.report('compare', exc)
    try:
        result = run(args.scenario, args.variants, args.seeds, args.first_seed,
                     args.plant_params, not args.no_floor, with_scope=not args.no_scope)
    except (ValueError, FileNotFoundError) as exc:
        print(f'compare: {exc}', file=sys.stderr)
        return 2
    js, md = write(args.out or results_dir() / 'compare', result)
    print(markdown(result))
    if args.update_docs:
        from . import doc_tables
        for path in doc_tables.write('floor', doc_data(result), doc_inputs()):
            print(f'Updated {path}.')
    print(f'Wrote {md} and {js}.')
    return 0


if __name__ == '__main__':
    sys.exit(main())
