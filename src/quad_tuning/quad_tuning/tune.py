"""
Run the paper's tuning protocol (Section 4: 30 agents, 100 iterations, 30 runs) per variant.

``python -m quad_tuning.tune --variant all --agents 30 --iterations 100 --runs 30 --seed 1``
tunes every variant with GWO (Eqs. (30)-(37)) on the cost of Eq. (38) and writes, per variant,
the tuned parameter file, the statistics over runs and the convergence curves, and across
variants the Wilcoxon rank-sum p-values (see quad_tuning.outputs). All runs of a variant advance
in lockstep, so each iteration is one evaluator call on runs x agents candidates.
"""
import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

from . import gwo, outputs
from .design import FUZZY_VARIANTS, VARIANTS, load_space
from .vector_width import use_wide_vectors


def parse_variants(text):
    """Return the list of variants named by `text` ('all', 'fuzzy' or comma-separated names)."""
    if text == 'all':
        return list(VARIANTS)
    if text == 'fuzzy':
        return list(FUZZY_VARIANTS)
    names = [v.strip() for v in text.split(',') if v.strip()]
    for name in names:
        if name not in VARIANTS:
            raise ValueError(f'Unknown variant {name!r}; use all, fuzzy or one of '
                             f'{", ".join(VARIANTS)}.')
    if not names:
        raise ValueError('No variant given; use all, fuzzy or a variant name.')
    return names


class Progress:
    """One status line per iteration: iteration, best cost, evaluations/s, time left."""

    def __init__(self, label, iterations, stream=sys.stderr, every_s=1.0, sink=None):
        """Report to `stream` (or call `sink(text)`) at most every `every_s` seconds."""
        self.label, self.iterations, self.stream, self.every_s = label, iterations, stream, every_s
        self.sink = sink
        self.start = time.monotonic()
        self.last = -1e9

    def __call__(self, t, best, evaluations):
        """Report iteration t (0-based) with the runs' best costs and the evaluations so far."""
        now = time.monotonic()
        if now - self.last < self.every_s and t + 1 < self.iterations:
            return
        self.last = now
        elapsed = max(now - self.start, 1e-9)
        left = elapsed / (t + 1) * (self.iterations - t - 1)
        text = (f'{self.label}: iteration {t + 1}/{self.iterations}  best J {np.min(best):.4g}'
                f'  median J {np.median(best):.4g}  {evaluations / elapsed:,.0f} eval/s'
                f'  {left:.0f} s left')
        if self.sink is not None:
            self.sink(text)
        else:
            end = '\n' if t + 1 == self.iterations else '\r'
            print(text.ljust(110), end=end, file=self.stream, flush=True)


def code_commit():
    """Return $QUAD_CODE_COMMIT or the git commit of the source tree (None if unknown)."""
    import os
    import subprocess
    if os.environ.get('QUAD_CODE_COMMIT'):
        return os.environ['QUAD_CODE_COMMIT']
    try:
        out = subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _threads():
    import numba
    return int(numba.get_num_threads())


def make_evaluator(kind, space, scenario, **options):
    """Return cost(X[M, d]) -> J[M] of the `batch` or `graph` evaluator."""
    if kind == 'batch':
        from .batch_eval import BatchEvaluator
        return BatchEvaluator(space, scenario, **options)
    if kind == 'graph':
        from .graph_eval import GraphEvaluator
        return GraphEvaluator(space, scenario, **options)
    raise ValueError(f'Unknown evaluator {kind!r}; use batch or graph.')


def tune_variant(space, cost, agents, iterations, runs, seed, schedule='quadratic',
                 progress=None):
    """
    Run `runs` GWO runs of one variant in lockstep; return (GwoResult, seconds, cpu_seconds).

    cpu_seconds is the process CPU time of the study (all threads): on a shared machine it
    tells the wall time what share of the cores the study had.
    """
    start = time.monotonic()
    cpu = time.process_time()
    result = gwo.minimize(cost, space.lower, space.upper, agents=agents, iterations=iterations,
                          runs=runs, seed=seed, schedule=schedule, callback=progress,
                          bounded=getattr(cost, 'accepts_bound', False))
    return result, time.monotonic() - start, time.process_time() - cpu


def variant_summary(space, result, seconds, settings, cpu_seconds=float('nan')):
    """Return the JSON summary of one variant's study."""
    best_run = int(np.argmin(result.best_cost))
    run_rows = []
    for r, idx in enumerate(result.run_indices):
        run_rows.append({
            'run_index': int(idx), 'seed_entropy': int(result.seed), 'spawn_key': [int(idx)],
            'best_cost': float(result.best_cost[r]),
            'best_vector': [float(v) for v in result.best_x[r]]})
    return {
        'variant': space.variant, 'cost': 'J = IAE_roll + IAE_pitch + IAE_yaw, Eq. (38) [deg s]',
        **settings, 'bounds_file': space.source, 'design_labels': list(space.labels),
        'lower': [float(v) for v in space.lower], 'upper': [float(v) for v in space.upper],
        'statistics': outputs.statistics(result.best_cost), 'best_run': best_run,
        'evaluations': int(result.evaluations), 'wall_time_s': round(seconds, 3),
        'cpu_time_s': round(cpu_seconds, 3),
        'load_average': [round(x, 2) for x in os.getloadavg()],
        'evaluations_per_s': round(result.evaluations / max(seconds, 1e-9), 1),
        'runs': run_rows}


def write_variant(out_dir, space, result, summary):
    """Write the tuned parameter file, the summary JSON and the curves (CSV + PNG)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    v = space.variant
    best = space.to_params(result.best_x[summary['best_run']])
    stats = summary['statistics']
    header = (f'Tuned by GWO ({summary["runs_requested"]} runs x {summary["agents"]} agents x '
              f'{summary["iterations"]} iterations, seed {summary["seed"]}) on '
              f'{summary["scenario"]}: best J = {stats["best"]:.4f} deg s (run '
              f'{summary["best_run"]}).\nProduced by: {summary["command"]}')
    outputs.write_parameter_file(out_dir / f'{v}.yaml', best, header)
    outputs.write_json(out_dir / f'{v}.summary.json', summary)
    outputs.write_curves_csv(out_dir / f'{v}.curves.csv', result.curves, summary['agents'])
    outputs.plot_curves(out_dir / f'{v}.curves.png', {v: result.curves},
                        f'GWO convergence, {v} ({result.curves.shape[0]} runs)')


def run(variants, agents=30, iterations=100, runs=30, seed=1, evaluator='batch',
        scenario='pulse', bounds=None, out_dir=None, schedule='quadratic', command='',
        sink=None, evaluator_options=None):
    """Tune each variant and write its outputs; return the cross-variant summary dict."""
    if out_dir is None:
        from quad_attitude_control.paths import config_dir
        out_dir = config_dir() / 'tuned'
    wide = use_wide_vectors()       # before the first compilation of this process
    settings = {'command': command, 'code_commit': code_commit(), 'threads': _threads(),
                'vector_bits': 512 if wide else 'host default',
                'scenario': scenario, 'evaluator': evaluator,
                'agents': agents, 'iterations': iterations, 'runs_requested': runs,
                'seed': seed, 'schedule': schedule}
    summaries = {}
    for v in variants:
        space = load_space(v, bounds if (bounds and len(variants) == 1) else None)
        cost = make_evaluator(evaluator, space, scenario, **(evaluator_options or {}))
        progress = Progress(v, iterations, sink=sink)
        result, seconds, cpu = tune_variant(space, cost, agents, iterations, runs, seed,
                                            schedule, progress)
        summary = variant_summary(space, result, seconds, settings, cpu)
        write_variant(out_dir, space, result, summary)
        summaries[v] = summary
    if len(variants) > 1:
        return merge(out_dir, variants, command)
    return summary_of(summaries)


def summary_of(summaries, costs=None, command=''):
    """Return the cross-variant summary: statistics per variant and Wilcoxon p-values."""
    if costs is None:
        costs = {v: np.array([r['best_cost'] for r in s['runs']]) for v, s in summaries.items()}
    first = next(iter(summaries.values()))
    return {'command': command or first['command'],
            'variant_commands': {v: s['command'] for v, s in summaries.items()},
            'scenario': first['scenario'], 'agents': first['agents'],
            'iterations': first['iterations'], 'runs': first['runs_requested'],
            'seed': first['seed'], 'code_commit': first.get('code_commit'),
            'variants': {v: {**s['statistics'], 'wall_time_s': s['wall_time_s'],
                             'cpu_time_s': s.get('cpu_time_s'),
                             'evaluations_per_s': s['evaluations_per_s'],
                             'threads': s.get('threads')}
                         for v, s in summaries.items()},
            'wilcoxon_ranksum_p': outputs.wilcoxon_table(costs) if len(costs) > 1 else {},
            'total_wall_time_s': round(sum(s['wall_time_s'] for s in summaries.values()), 3)}


def merge(out_dir, variants, command='', note=''):
    """Write summary.json and convergence.png across the variants' outputs in out_dir."""
    import csv
    out_dir = Path(out_dir)
    summaries, curves = {}, {}
    for v in variants:
        path = out_dir / f'{v}.summary.json'
        if not path.exists():
            raise ValueError(f'{path} is missing; tune {v} first.')
        summaries[v] = json.loads(path.read_text())
        with open(out_dir / f'{v}.curves.csv') as f:
            rows = list(csv.reader(f))
        runs = [i for i, h in enumerate(rows[0]) if h.startswith('run_')]
        curves[v] = np.array([[float(r[i]) for r in rows[1:]] for i in runs])
    total = summary_of(summaries, command=command)
    if note:
        total['note'] = note
    outputs.write_json(out_dir / 'summary.json', total)
    outputs.plot_curves(out_dir / 'convergence.png', curves,
                        f'GWO convergence on {total["scenario"]}: median and IQR over '
                        f'{total["runs"]} runs')
    return total


def build_parser():
    """Return the command-line parser of the tuner."""
    p = argparse.ArgumentParser(prog='python -m quad_tuning.tune', description=__doc__.split(
        '\n\n')[0].strip())
    p.add_argument('--variant', default='all', help="a variant, comma list, 'fuzzy' or 'all'")
    p.add_argument('--agents', type=int, default=30)
    p.add_argument('--iterations', type=int, default=100)
    p.add_argument('--runs', type=int, default=30)
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--evaluator', choices=('batch', 'graph'), default='batch')
    p.add_argument('--scenario', default='pulse', help='name in config/scenarios or a path')
    p.add_argument('--bounds', default=None, help='bounds YAML (one variant only)')
    p.add_argument('--schedule', choices=gwo.SCHEDULES, default='quadratic',
                   help='k schedule: quadratic = Eq. (37), linear = original GWO')
    p.add_argument('--out', default=None, help='output folder (default config/tuned)')
    p.add_argument('--plant-params', default=None,
                   help='plant_sim parameter file of the stand to tune on (default '
                        'config/plant_sim.yaml), e.g. one written by quad_tuning.identify')
    p.add_argument('--merge', action='store_true',
                   help='only write summary.json (Wilcoxon) from the variants already in --out')
    p.add_argument('--note', default='', help='a note stored in summary.json (with --merge)')
    return p


def main(argv=None):
    """Parse the command line, run the study, print where the outputs went."""
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    try:
        variants = parse_variants(args.variant)
        if args.bounds and len(variants) > 1:
            raise ValueError('--bounds applies to one variant; pass --variant with one name.')
        for name in ('agents', 'iterations', 'runs'):
            if getattr(args, name) < (3 if name == 'agents' else 1):
                raise ValueError(f'--{name} is too small.')
        command = 'python -m quad_tuning.tune ' + ' '.join(shlex.quote(a) for a in argv)
        if args.merge:
            from quad_attitude_control.paths import config_dir
            total = merge(args.out or config_dir() / 'tuned', variants, command, args.note)
            print(json.dumps(total['wilcoxon_ranksum_p'], indent=1))
            return 0
        options = None
        if args.plant_params:
            if args.evaluator != 'batch':
                raise ValueError('--plant-params is for the batch evaluator; the graph '
                                 'evaluator flies the running plant_sim (start it with '
                                 '--params-file).')
            from .identify.params_file import load_plant_params
            options = {'plant_params': load_plant_params(args.plant_params)}
        total = run(variants, args.agents, args.iterations, args.runs, args.seed,
                    args.evaluator, args.scenario, args.bounds, args.out, args.schedule,
                    command, evaluator_options=options)
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    for v, s in total['variants'].items():
        print(f'{v:<24} best {s["best"]:.4f}  median {s["median"]:.4f}  worst {s["worst"]:.4f}'
              f'  ({s["wall_time_s"]:.1f} s, {s["evaluations_per_s"]:,.0f} eval/s)')
    print(f'total {total["total_wall_time_s"] / 60:.2f} min')
    return 0


if __name__ == '__main__':
    sys.exit(main())
