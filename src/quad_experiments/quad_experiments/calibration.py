"""
`python -m quad_experiments.calibration`: the sensor noise that matches the paper's stand.

The paper's Table 5 holds yaw at 0 on the pulse test with MAE 0.10-0.64 deg and RMSE
0.04-0.18 deg (its four controllers). Every sensor noise term of the reference profile
(config/plant_profiles/noisy.yaml: white attitude and rate noise, attitude and rate vibration)
is scaled by f; for each f every tuned variant flies the held-out seeds (seed_study) and the
measured yaw MAE and RMSE are averaged over the seeds. The chosen f is the grid point where every
variant's yaw MAE and RMSE lie inside the paper's ranges with the largest margin (`choose`);
config/plant_sim.yaml and quad_plant_sim/params.py carry
f times the reference. Writes calibration.json and noise_calibration.png (default
results/calibration/; docs/noise_calibration.md shows the committed figure).
"""
import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from quad_attitude_control.paths import config_dir, results_dir
from quad_experiments import report

from . import episode_metrics as em
from . import seed_study
from .gains import gains
from .stats import mean_ci

NOISE_TERMS = ('sensor.attitude_noise_std', 'sensor.rate_noise_std',
               'sensor.vibration_attitude', 'sensor.vibration_rate')
PAPER_YAW = {'mae': (0.10, 0.64), 'rmse': (0.04, 0.18)}      # [deg], Table 5 min..max
SCALES = (0.05, 0.07, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.7, 1.0)
YAW = 2


def reference_profile():
    """Return the reference (former default) plant parameters: config/plant_profiles/noisy."""
    return seed_study.plant_file_params(config_dir() / 'plant_profiles' / 'noisy.yaml')


def scaled(params, f):
    """Return params with every sensor noise term multiplied by f."""
    return dict(params, **{k: params[k] * f for k in NOISE_TERMS})


def paper_yaw():
    """Return {variant: (MAE, RMSE)} of the paper's held yaw [deg]."""
    return {v: (report.PAPER_TABLE5[v]['yaw'][1], report.PAPER_TABLE5[v]['yaw'][2])
            for v in report.FUZZY_VARIANTS}


def sweep(scales=SCALES, variants=report.ALL_VARIANTS, n_seeds=seed_study.DEFAULT_SEEDS,
          scenario='pulse', progress=sys.stderr):
    """Return {variant: {'mae': [ci per f], 'rmse': [ci per f]}}: measured held yaw [deg]."""
    ref = reference_profile()
    seeds = seed_study.held_out_seeds(n_seeds)
    out = {v: {'mae': [], 'rmse': []} for v in variants}
    params = {v: gains(v)[0] for v in variants}
    for n, f in enumerate(scales, 1):
        study = seed_study.SeedStudy(scenario, scaled(ref, f), seeds)
        for v in variants:
            m = study.run(v, params[v])['metrics'][:, em.MEASURED]
            out[v]['mae'].append(mean_ci(m[:, em.MAE, YAW]))
            out[v]['rmse'].append(mean_ci(m[:, em.RMSE, YAW]))
        progress.write(f'[{n}/{len(scales)}] noise scale f = {f:.2f}: yaw MAE '
                       f"{np.mean([out[v]['mae'][-1]['mean'] for v in variants]):.3f} deg, "
                       f"RMSE {np.mean([out[v]['rmse'][-1]['mean'] for v in variants]):.3f} "
                       'deg (mean over variants)\n')
        progress.flush()
    return out


def margin(curves, i):
    """Return the least log-distance of any variant's yaw MAE/RMSE at scale i inside the range."""
    m = math.inf
    for c in curves.values():
        for key, (lo, hi) in PAPER_YAW.items():
            x = c[key][i]['mean']
            m = min(m, math.log(x / lo), math.log(hi / x))
    return m


def choose(scales, curves):
    """
    Return (f, index): the scale that puts every variant's held yaw inside the paper's range.

    Among the grid points where every variant's mean yaw MAE and RMSE lie inside the paper's
    Table 5 ranges, the one with the largest margin (log-distance to the nearer end); if none
    does, the one whose variant-mean MAE/RMSE lie nearest (in log) the ranges' middles.
    """
    margins = [margin(curves, i) for i in range(len(scales))]
    i = int(np.argmax(margins))
    if margins[i] > 0.0:
        return scales[i], i
    target = {k: math.sqrt(lo * hi) for k, (lo, hi) in PAPER_YAW.items()}
    dist = [sum(math.log(np.mean([c[k][j]['mean'] for c in curves.values()]) / target[k]) ** 2
                for k in PAPER_YAW) for j in range(len(scales))]
    i = int(np.argmin(dist))
    return scales[i], i


def figure(scales, curves, f, path):
    """Plot yaw MAE and RMSE [deg] vs f per variant, the paper's range and the chosen f."""
    from quad_experiments import figures
    plt = figures.plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, key in zip(axes, ('mae', 'rmse')):
        lo, hi = PAPER_YAW[key]
        ax.axhspan(lo, hi, color='0.85', label='paper Table 5: range of its 4 controllers')
        for v, c in curves.items():
            mean = [x['mean'] for x in c[key]]
            half = [x['half'] for x in c[key]]
            ax.errorbar(scales, mean, yerr=half, marker='o', ms=3, lw=1.0, capsize=2,
                        label=report.LABELS[v])
        ax.axvline(f, color='k', ls='--', lw=1.0, label=f'chosen f = {f:g}')
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlabel('noise scale f (x the former default, config/plant_profiles/noisy.yaml) [-]')
        ax.set_ylabel(f'held yaw {key.upper()} on pulse, measured [deg]')
        ax.grid(alpha=0.3, which='both')
    axes[0].set_title('Yaw MAE vs sensor noise (mean ± 95 % CI, held-out seeds)')
    axes[1].set_title('Yaw RMSE vs sensor noise')
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc='lower center', ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def default_scale(ref=None):
    """Return the default stand's noise scale: config/plant_sim.yaml's terms / the reference."""
    ref = reference_profile() if ref is None else ref
    default = seed_study.plant_file_params(config_dir() / 'plant_sim.yaml')
    ratios = {k: default[k] / ref[k] for k in NOISE_TERMS}
    return ratios[NOISE_TERMS[0]], ratios


def doc_inputs():
    """Return the files the calibration's docs table depends on (their sha256 is checked)."""
    config = config_dir()
    return (sorted((config / 'tuned').glob('*.yaml'))
            + [config / 'plant_profiles' / 'noisy.yaml', config / 'plant_sim.yaml',
               config / 'scenarios' / 'pulse.yaml'])


def doc_blocks(doc):
    """Return {'noise_calibration.md': {block: Markdown}} from a calibration.json record."""
    scales, chosen = doc['scales'], doc['chosen_scale']
    curves = {v: doc['yaw_deg'][v] for v in report.ALL_VARIANTS if v in doc['yaw_deg']}
    head = ['f [-]'] + [report.LABELS[v].replace(' (not in the paper)', '') for v in curves]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for n, f in enumerate(scales):
        cells = [f"{c['mae'][n]['mean']:.3f} / {c['rmse'][n]['mean']:.3f}"
                 for c in curves.values()]
        label = f'{f:g}' + (' (noisy.yaml)' if f == 1.0 else '')
        if f == chosen:
            cells, label = [f'**{c}**' for c in cells], f'**{label}**'
        lines.append('| ' + ' | '.join([label] + cells) + ' |')
    paper = doc['paper_yaw_deg']
    lines.append('| paper | ' + ' | '.join(
        f'{paper[v][0]:.2f} / {paper[v][1]:.2f}' if v in paper else '–' for v in curves) + ' |')
    table = '\n'.join(lines)
    d = doc['default_scale']
    same = abs(d - chosen) <= 1e-9 * max(1.0, chosen)
    choice = (f"**The rule picks f = {chosen:g}** (margin {doc['margin']:.3f} in log inside the "
              f"paper's ranges), over {len(doc['seeds'])} held-out seeds with the gains of "
              f"config/tuned at commit {doc['commit'][:12]}. **The default stand "
              f"(config/plant_sim.yaml) is at f = {d:g}**: "
              + ('the rule and the default agree.' if same else
                 'the rule and the default differ; the default is not changed by this command '
                 '(a change of the stand\'s noise is a decision, with a re-tune after it).'))
    return {'noise_calibration.md': {'calibration-table': table, 'calibration-choice': choice}}


def main(argv=None):
    """Run the sweep, pick f, write calibration.json and the figure; print the table."""
    parser = argparse.ArgumentParser(prog='python -m quad_experiments.calibration',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seeds', type=int, default=seed_study.DEFAULT_SEEDS)
    parser.add_argument('--out', type=Path, default=None,
                        help='default: results/calibration (docs/figures holds the committed '
                             'figure)')
    parser.add_argument('--update-docs', action='store_true',
                        help='rewrite the generated blocks of docs/noise_calibration.md and '
                             'docs/figures/noise_calibration.png (needs the default --seeds)')
    args = parser.parse_args(argv)
    if args.update_docs and args.seeds != seed_study.DEFAULT_SEEDS:
        parser.error(f'--update-docs writes the documented run: keep --seeds '
                     f'{seed_study.DEFAULT_SEEDS}.')
    out = args.out or results_dir() / 'calibration'
    out.mkdir(parents=True, exist_ok=True)
    curves = sweep(n_seeds=args.seeds)
    f, i = choose(SCALES, curves)
    ref = reference_profile()
    png = figure(SCALES, curves, f, out / 'noise_calibration.png')
    doc = {'scales': SCALES, 'chosen_scale': f, 'paper_yaw_range_deg': PAPER_YAW,
           'paper_yaw_deg': paper_yaw(), 'seeds': seed_study.held_out_seeds(args.seeds),
           'reference': {k: ref[k] for k in NOISE_TERMS},
           'chosen': {k: ref[k] * f for k in NOISE_TERMS}, 'yaw_deg': curves,
           'margin': margin(curves, i), 'default_scale': default_scale(ref)[0]}
    from . import doc_tables
    doc['commit'] = doc_tables.commit()
    (out / 'calibration.json').write_text(json.dumps(doc, indent=2) + '\n')
    if args.update_docs:
        import shutil
        shutil.copyfile(png, doc_tables.docs_dir() / 'figures' / 'noise_calibration.png')
        for path in doc_tables.write('noise_calibration', doc, doc_inputs()):
            print(f'Updated {path}.')
    print(f"{'f [-]':>6}" + ''.join(f'{v[:22]:>24}' for v in curves))
    for n, s in enumerate(SCALES):
        print(f'{s:>6.2f}' + ''.join(
            f"{c['mae'][n]['mean']:>11.3f} /{c['rmse'][n]['mean']:>6.3f} deg " for c in
            curves.values()))
    print(f'\ndefault stand (config/plant_sim.yaml): f = {doc["default_scale"]:g}')
    print(f'chosen f = {f:g}, margin {margin(curves, i):.3f} in log inside the range '
          '(yaw MAE / RMSE [deg], mean over held-out seeds, per variant; '
          f'paper: MAE {PAPER_YAW["mae"]}, RMSE {PAPER_YAW["rmse"]} deg)')
    for k in NOISE_TERMS:
        print(f'  {k}: {ref[k]:.6g} -> {ref[k] * f:.6g}')
    print(f'Wrote {png} and {out / "calibration.json"}.')
    return 0


if __name__ == '__main__':
    sys.exit(main())
