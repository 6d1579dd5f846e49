"""
`make robustness`: which controller holds when the stand is not the model.

Monte Carlo through the batch evaluator (the same compiled controller + plant kernels as the
tuner and the nodes): N seeded trials, each a stand whose mass, inertias and motor constants are
drawn within ±uncertainty (quad_plant_sim.model.perturb_plant), with its own sensor-noise
stream and a random 1−cos gust torque on every axis. Every variant flies the same N trials
(paired), with its tuned gains (config/tuned/, else its preset). Writes
results/robustness/: robustness.json, robustness.md (median and 90th percentile of the cost per
variant) and a box plot.
"""
import argparse
import json
import sys
import time

import numpy as np

from quad_attitude_control import packing
from quad_attitude_control.paths import results_dir
from quad_experiments import figures, report
from quad_plant_sim import disturbance, inputs, model, sensor
from quad_scenarios.scenario import ScenarioError, load_scenario
from quad_tuning.batch_eval import (BLOCK, ST_DONE, ST_NONFINITE, ST_PINNED, Episodes,
                                    episode_costs)
from quad_experiments.gains import gains_file
from quad_tuning.outputs import load_parameter_file


def trial_plants(episodes, trials, uncertainty, gust_nm, seed):
    """Return (Pp, Dp, X0, S0, rng) of `trials` perturbed stands with random gusts."""
    st = episodes.stand
    pp = model.perturb_plant(np.repeat(st.Pp, trials, axis=0), uncertainty, seed)
    draw = np.random.default_rng([int(seed), 1])
    duration = episodes.scenario.duration_s
    rows = []
    for _ in range(trials):
        torque = draw.uniform(-gust_nm, gust_nm, 3)
        rows.append({'disturbance.gust_start_s': float(draw.uniform(1.0, duration - 2.0)),
                     'disturbance.gust_duration_s': float(draw.uniform(0.3, 1.5)),
                     'disturbance.gust_torque_roll': float(torque[0]),
                     'disturbance.gust_torque_pitch': float(torque[1]),
                     'disturbance.gust_torque_yaw': float(torque[2])})
    dp = disturbance.pack_disturbance(rows)
    x0 = model.initial_state(pp, np.repeat(st.X[:, [model.X_ROLL, model.X_PITCH, model.X_YAW]],
                                           trials, axis=0))
    s0 = np.zeros((trials, st.S.shape[1]))
    sensor.sensor_reset(x0, s0)
    rng = sensor.init_rng(seed, trials)
    return pp, dp, x0, s0, rng


def variant_costs(episodes, variant, plants):
    """Return (J [N] deg s, status [N]) of one variant's gains on every trial stand."""
    pp, dp, x0, s0, rng = plants
    params = load_parameter_file(gains_file(variant)[0])
    params.pop('variant', None)
    params['rate_hz'] = episodes.scenario.rate_hz
    n = pp.shape[0]
    vid, P = packing.pack_params(variant, [params] * n)
    out, status = np.empty(n), np.zeros(n, dtype=np.int64)
    st = episodes.stand
    episode_costs(vid, np.ascontiguousarray(P), pp, dp, x0.copy(), s0.copy(), rng.copy(),
                  np.empty((0, sensor.NOISE)), episodes.R, st.substeps_per_step, st.h,
                  episodes.ts, episodes.stop_rad, episodes.max_on_stop, np.full(n, np.inf), 10,
                  BLOCK, episodes.roundtrip, out, status)
    return out, status


def summarise(costs, status):
    """Return median, 90th percentile, mean and the share of trials that left the envelope."""
    lost = np.isin(status, (ST_NONFINITE, ST_PINNED))
    return {'median': float(np.median(costs)), 'p90': float(np.percentile(costs, 90)),
            'mean': float(np.mean(costs)), 'left_envelope': float(np.mean(lost)),
            'completed': float(np.mean(status == ST_DONE)), 'trials': int(costs.size)}


def table(rows):
    """Return the median / p90 table as Markdown."""
    lines = ['| variant | gains | median J [deg s] | p90 J [deg s] | left envelope |',
             '|---|---|---|---|---|']
    for variant, row in rows.items():
        lines.append(f"| {report.LABELS[variant]} | {row['gains']} | {row['median']:.1f} | "
                     f"{row['p90']:.1f} | {100 * row['left_envelope']:.0f} % |")
    return '\n'.join(lines)


def parse_args(argv):
    """Parse the Monte Carlo options."""
    parser = argparse.ArgumentParser(prog='make robustness', description=__doc__.split('\n')[1])
    parser.add_argument('--trials', type=int, default=200)
    parser.add_argument('--uncertainty', type=float, default=0.2,
                        help='relative spread of mass, inertias, motor constants (0.2 = ±20 %%)')
    parser.add_argument('--gust', type=float, default=0.08, help='max gust torque per axis [N m]')
    parser.add_argument('--seed', type=int, default=7)
    parser.add_argument('--scenario', default='pulse')
    parser.add_argument('--variants', default=','.join(report.ALL_VARIANTS))
    parser.add_argument('--out', default=None, help='default: results/robustness')
    args = parser.parse_args(argv)
    if args.trials < 2 or not 0.0 <= args.uncertainty < 1.0 or args.gust < 0.0:
        parser.error('use --trials >= 2, 0 <= --uncertainty < 1 and --gust >= 0.')
    return args


def check_inputs(args):
    """Return the variants after checking them and the scenario (InputError: one sentence)."""
    variants = inputs.variants(args.variants)
    try:
        load_scenario(args.scenario)
    except ScenarioError as exc:
        raise inputs.InputError(f'--scenario: {exc}') from None
    return variants


def main(argv=None):
    """Run the Monte Carlo and write its table, JSON and box plot."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        variants = check_inputs(args)
    except inputs.InputError as exc:
        return inputs.report('make robustness', exc)
    out = results_dir() / 'robustness' if args.out is None else __import__('pathlib').Path(
        args.out)
    out.mkdir(parents=True, exist_ok=True)
    episodes = Episodes(args.scenario, noise=True)
    plants = trial_plants(episodes, args.trials, args.uncertainty, args.gust, args.seed)
    rows, costs = {}, {}
    for i, variant in enumerate(variants):
        start = time.monotonic()
        J, status = variant_costs(episodes, variant, plants)
        rows[variant] = dict(summarise(J, status), gains='tuned' if gains_file(variant)[1]
                             else 'preset')
        costs[variant] = J
        print(f'[{i + 1}] {variant:<24} {args.trials} trials in {time.monotonic() - start:5.1f} s:'
              f" median {rows[variant]['median']:.1f}, p90 {rows[variant]['p90']:.1f} deg s",
              flush=True)
    text = table(rows)
    settings = vars(args) | {'out': str(out)}
    (out / 'robustness.json').write_text(json.dumps(
        {'settings': settings, 'variants': rows,
         'costs': {v: c.tolist() for v, c in costs.items()}}, indent=2) + '\n')
    figures.cost_boxplot(costs, out / 'robustness_boxplot.png',
                         f'Cost over {args.trials} perturbed stands (±{100 * args.uncertainty:.0f}'
                         f' % mass, inertia, motors; noise; gusts ≤ {args.gust} N m)')
    (out / 'robustness.md').write_text(
        f'# Robustness Monte Carlo ({args.scenario})\n\n{text}\n\nSettings: '
        f'`{json.dumps(settings)}`\n\n![box plot](robustness_boxplot.png)\n')
    print(text)
    print(f'\nWrote {out}/robustness.md, robustness.json, robustness_boxplot.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
