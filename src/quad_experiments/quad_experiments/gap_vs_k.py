"""
The generalisation gap against the number K of training noise seeds (how TRAIN_SEEDS was chosen).

    python -m quad_experiments.gap_vs_k --variants it2_fopid --k 1,2,4 --runs 6

For every K, tunes each variant with the robust protocol's evaluator (seeds 1..K, no warm start,
no refinement, no long-run check: GWO alone, the part that can fit the noise) and scores the
best set of every run on the held-out seeds (tune.HELDOUT_SEEDS seeds from tune.HELDOUT_SEED0).
Prints and writes results/gap_vs_k/gap_vs_k.json and .png: per K and variant the mean training
cost, the mean held-out cost and the gap (training - held-out) / held-out [%], with the wall time.
"""
import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from quad_tuning import tune
from quad_tuning.batch_eval import BatchEvaluator
from quad_tuning.design import load_space


def measure(variants, ks, agents, iterations, runs, seed, plant_params=None, sink=None):
    """Return rows {variant, k, train_mean, heldout_mean, gap_pct, seconds} (see the module)."""
    rows = []
    held_seeds = range(tune.HELDOUT_SEED0, tune.HELDOUT_SEED0 + tune.HELDOUT_SEEDS)
    for v in variants:
        space = load_space(v)
        held = BatchEvaluator(space, 'pulse', plant_params=plant_params, seeds=held_seeds)
        for k in ks:
            with tempfile.TemporaryDirectory() as out:
                start = time.monotonic()
                tune.run([v], agents, iterations, runs, seed, out_dir=out, command='gap_vs_k',
                         sink=sink or (lambda text: None), protocol='robust', train_seeds=k,
                         warm_start=False, refine_iterations=0, accept=False,
                         plant_params=plant_params, scenario='pulse')
                seconds = time.monotonic() - start
                summary = json.loads((Path(out) / f'{v}.summary.json').read_text())
            X = np.array([r['best_vector'] for r in summary['runs']])
            train = np.array([r['best_cost'] for r in summary['runs']])
            test = held(X)
            rows.append({'variant': v, 'k': k, 'runs': runs,
                         'train_mean': float(train.mean()), 'heldout_mean': float(test.mean()),
                         'gap_pct': float(100 * np.mean((train - test) / test)),
                         'gap_pct_per_run': [float(x) for x in 100 * (train - test) / test],
                         'seconds': round(seconds, 1)})
            r = rows[-1]
            print(f'{v:<22} K={k:<2} train {r["train_mean"]:8.3f}  held-out '
                  f'{r["heldout_mean"]:8.3f}  gap {r["gap_pct"]:+6.2f} %  ({seconds:.0f} s)',
                  flush=True)
    return rows


def plot(rows, path):
    """Plot the gap [%] against K per variant."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for v in dict.fromkeys(r['variant'] for r in rows):
        sel = [r for r in rows if r['variant'] == v]
        ax.plot([r['k'] for r in sel], [r['gap_pct'] for r in sel], 'o-', label=v)
    ax.axhline(-1.0, color='grey', ls='--', lw=1, label='target: gap within 1 %')
    ax.axhline(1.0, color='grey', ls='--', lw=1)
    ax.set_xlabel('training noise seeds K')
    ax.set_ylabel('gap, (training - held-out) / held-out [%]')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    """Run the measurement and write its JSON and figure."""
    from quad_attitude_control.paths import results_dir
    p = argparse.ArgumentParser(prog='python -m quad_experiments.gap_vs_k',
                                description=__doc__.split('\n\n')[0].strip())
    p.add_argument('--variants', default='it2_fopid')
    p.add_argument('--k', default='1,2,4')
    p.add_argument('--agents', type=int, default=30)
    p.add_argument('--iterations', type=int, default=100)
    p.add_argument('--runs', type=int, default=6)
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--plant-params', default=None, help='plant_sim parameter file')
    p.add_argument('--out', default=None, help='folder (default results/gap_vs_k)')
    args = p.parse_args(argv)
    plant = None
    if args.plant_params:
        from quad_plant_sim.params import BY_NAME
        from quad_tuning.outputs import load_parameter_file
        plant = {k: v for k, v in load_parameter_file(args.plant_params, 'plant_sim').items()
                 if k in BY_NAME}
    rows = measure(tune.parse_variants(args.variants), [int(k) for k in args.k.split(',')],
                   args.agents, args.iterations, args.runs, args.seed, plant)
    out = Path(args.out or results_dir() / 'gap_vs_k')
    out.mkdir(parents=True, exist_ok=True)
    command = ' '.join(['python -m quad_experiments.gap_vs_k']
                       + list(sys.argv[1:] if argv is None else argv))
    (out / 'gap_vs_k.json').write_text(json.dumps(
        {'command': command, 'machine': tune.machine(), 'rows': rows}, indent=1) + '\n')
    plot(rows, out / 'gap_vs_k.png')
    print(f'written {out / "gap_vs_k.json"} and gap_vs_k.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
