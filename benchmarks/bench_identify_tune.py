"""
End to end on stands of known truth: record -> identify -> tune on the twin -> fly on the truth.

`python benchmarks/bench_identify_tune.py --out F.json [--quick]`: for held-out stand seeds
(101.., not those of the tests), draws the true stand, writes it as a plant file, flies and
records config/scenarios/identify.yaml, identifies the twin, then tunes each variant with
`python -m quad_tuning.tune --plant-params FILE` (reduced budget) three times: on the true stand,
on the twin and on the default stand (config/plant_sim.yaml, what a user without
identification would tune on), for the PID and it2_fopid. Each tuned gain set is flown on the
true stand on `pulse` with 20 sensor-noise seeds the tuner never saw; the figure is the mean
cost ratio to the gains tuned on the true stand.
"""
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import benchlib  # noqa: E402

BUDGET = ['--runs', '10', '--agents', '30', '--iterations', '60']
VARIANTS = ('pid', 'it2_fopid')
HELD_OUT = range(1000, 1020)


def tune(variant, plant_file, out):
    """Tune `variant` on a plant file; return the tuned parameters."""
    from quad_tuning.outputs import load_parameter_file
    cmd = [sys.executable, '-m', 'quad_tuning.tune', '--variant', variant, *BUDGET, '--out',
           str(out)]
    if plant_file:
        cmd += ['--plant-params', str(plant_file)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return load_parameter_file(Path(out) / f'{variant}.yaml')


def held_out_costs(variant, truth, params):
    """Return the pulse costs [deg s] of `params` on the true stand, one per held-out seed."""
    from quad_tuning.batch_eval import Episodes
    return np.array([Episodes('pulse', dict(truth, **{'sensor.seed': s}))
                     .params_costs(variant, [params])[0][0] for s in HELD_OUT])


def one_stand(seed, tmp):
    """Return [{'variant', 'twin': ratio, 'default': ratio, ...}] for one true stand."""
    from quad_identification.cli import build_parser, run
    from quad_identification.flight import fly_to_bag, random_stand
    from quad_identification.params_file import base_plant_file, write_plant_file
    tmp = Path(tmp)
    truth = random_stand(seed)
    truth_file = write_plant_file(tmp / f'truth{seed}.yaml', base_plant_file(), truth,
                                  f'true stand {seed}')
    fly_to_bag(tmp / f'bag{seed}', 'identify', truth, 'pid')
    twin_file = tmp / f'twin{seed}.yaml'
    run(build_parser().parse_args([str(tmp / f'bag{seed}'), '--out', str(twin_file),
                                   '--quiet']), 'bench')
    return [compare(v, seed, truth, truth_file, twin_file, tmp) for v in VARIANTS]


def compare(variant, seed, truth, truth_file, twin_file, tmp):
    """Tune `variant` on the truth, the twin and the default stand; fly each on the truth."""
    costs = {name: held_out_costs(variant, truth, tune(variant, f, tmp / f'{variant}{name}{seed}'))
             for name, f in (('truth', truth_file), ('twin', twin_file), ('default', None))}
    out = {k: float(np.mean(v) / np.mean(costs['truth'])) for k, v in costs.items()}
    out['variant'] = variant
    out['truth_cost'] = float(np.mean(costs['truth']))
    paired = {k: costs[k] - costs['truth'] for k in ('twin', 'default')}
    half = {k: 2.093 * np.std(d, ddof=1) / np.sqrt(len(d)) for k, d in paired.items()}
    print(f'stand {seed}, {variant}: mean held-out cost on the truth [deg s] ' + ', '.join(
        f'{k} {np.mean(v):.3f}' for k, v in costs.items()) + '; paired minus truth-tuned: '
        + ', '.join(f'{k} {np.mean(d):+.3f} +- {half[k]:.3f}' for k, d in paired.items()),
        file=sys.stderr)
    return out


def main():
    """Run the stands, print and save the figures."""
    args = benchlib.parse_args(__doc__.splitlines()[1])
    seeds = range(101, 102 if args.quick else 104)
    with tempfile.TemporaryDirectory() as tmp, benchlib.StealMeter() as steal:
        rows = [row for s in seeds for row in one_stand(s, tmp)]
    figures = {}
    for v in VARIANTS:
        mine = [r for r in rows if r['variant'] == v]
        figures[f'identify_tuned_twin_cost_ratio_max_{v}'] = benchlib.figure(
            max(r['twin'] for r in mine), 'x truth-tuned', '<= 1.05', len(mine))
        figures[f'identify_tuned_default_cost_ratio_max_{v}'] = benchlib.figure(
            max(r['default'] for r in mine), 'x truth-tuned', '', len(mine))
    figures['identify_tune_steal_pct'] = benchlib.figure(steal.rounded(), '%', '', 1)
    benchlib.emit(figures, args.out)


if __name__ == '__main__':
    main()
