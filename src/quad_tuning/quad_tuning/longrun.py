"""
Long flights of a controller: adaptive gains, lambda(t) and the per-cycle IAE over minutes.

    python -m quad_tuning.longrun --variant adaptive_it2_fopid \
        --params config/tuned/adaptive_it2_fopid.yaml --scenario pulse_10min

flies the variant on the scenario (default `pulse_10min`: 20 cycles of `pulse`) with the same
law and stand kernels as the nodes (AttitudeLaw + Stand, one step per sample as the lockstep
graph orders them), and reports per axis Kp(t), Kd(t), lambda(t) at the end of every cycle, the
per-cycle IAE [deg s] (Eq. 41 summed over the axes, per cycle of the scenario's period_s), and
whether a projection bound was reached. `acceptance` is the check the tuner applies before it
writes a tuned set (DESIGN [I-7], §7): the gains stay off their projection bounds and the last
cycle's IAE is within `max_growth` of the first.
"""
import argparse
import json
import sys

import numpy as np

from quad_attitude_control import params as cparams
from quad_attitude_control.law import AttitudeLaw
from quad_plant_sim.stand import Stand

from .batch_eval import default_plant_params
from quad_scenarios.scenario import load_scenario

AXES = cparams.AXES
ADAPTIVE = ('adaptive_it2_fopid', 'adaptive_it2_nl_fopid')


def fly(variant, params, scenario='pulse_10min', plant_params=None, noise=None, seed=None):
    """
    Fly one controller through the scenario; return a dict of arrays (one row per sample).

    't' [K] s, 'r', 'y', 'y_true' [K, 3] rad, 'kp', 'kd', 'lam' [K, 3] (the adaptive gains and
    the sliding-surface slope used at each step), 'esc' [K, 4] us. The measured attitude goes
    to the controller as /attitude delivers it (no quaternion round trip here: the long-run
    figures are about drift, not about the last bit).
    """
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    base = default_plant_params() if plant_params is None else dict(plant_params)
    pp = sc.plant_params(base)
    pp['rate_hz'] = sc.rate_hz
    if noise is not None:
        pp['sensor.noise'] = bool(noise)
    if seed is not None:
        pp['sensor.seed'] = int(seed)
    row = {k: v for k, v in params.items() if k != 'variant'}
    law = AttitudeLaw(variant, row, rate_hz=sc.rate_hz)
    stand = Stand(pp, n=1)
    t = sc.sample_times()
    R = sc.setpoints(t)
    K = len(t)
    out = {name: np.empty((K, 3)) for name in ('y', 'y_true', 'kp', 'kd', 'lam')}
    out['esc'] = np.empty((K, 4))
    idx = {f: [law_signal_index(f'{a}.{f}') for a in AXES] for f in ('kp', 'kd', 'lam')}
    for k in range(K):
        att, rates = stand.measure()
        out['y'][k] = att[0]
        out['y_true'][k] = stand.true_attitude()[0]
        esc = law.step(R[k], att[0], rates[0])
        row = law.signal_row()
        for f in ('kp', 'kd', 'lam'):
            out[f][k] = row[idx[f]]
        out['esc'][k] = esc[0]
        stand.advance(esc)
    out.update(t=t, r=R, dt=sc.dt, period_s=sc.period_s or sc.duration_s)
    return out


def law_signal_index(name):
    """Return the index of a /controller/state signal name in the law's signal row."""
    from quad_attitude_control.variants import SIGNAL_NAMES
    return SIGNAL_NAMES.index(name)


def cycle_iae(run):
    """Return the IAE [deg s] of every full cycle (sum over axes), float64[C]."""
    err = run['r'] - run['y']
    err[:, 2] = (err[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    per = int(round(run['period_s'] / run['dt']))
    c = len(err) // per
    e = np.abs(err[:c * per]).sum(axis=1).reshape(c, per)
    return np.degrees(e.sum(axis=1) * run['dt'])


def summary(run, params, max_growth=0.10):
    """Return the long-run figures of a flight and whether it passes the acceptance check."""
    iae = cycle_iae(run)
    per = int(round(run['period_s'] / run['dt']))
    full = cparams.complete({k: v for k, v in params.items() if k != 'variant'})
    axes = {}
    at_bound = False
    last_min = int(round(60.0 / run['dt']))
    for i, a in enumerate(AXES):
        kp, kd = run['kp'][:, i], run['kd'][:, i]
        lo_hi = {'kp': (full[f'{a}.kp_min'], full[f'{a}.kp_max']),
                 'kd': (full[f'{a}.kd_min'], full[f'{a}.kd_max'])}
        hit = {}
        for name, x in (('kp', kp), ('kd', kd)):
            lo, hi = lo_hi[name]
            # a bound counts as reached only where the initial value is not on it already
            hit[name] = bool((x.max() >= hi and x[0] < hi) or (x.min() <= lo and x[0] > lo))
        at_bound = at_bound or hit['kp'] or hit['kd']
        axes[a] = {
            'kp_start': float(kp[0]), 'kp_end': float(kp[-1]),
            'kd_start': float(kd[0]), 'kd_end': float(kd[-1]),
            'kp_cycle_end': [float(x) for x in kp[per - 1::per]],
            'kd_cycle_end': [float(x) for x in kd[per - 1::per]],
            'lam_mean_last_cycle': float(run['lam'][-per:, i].mean()),
            # same phase of the cycle one minute apart: the drift, not the adaptation's swing
            'kp_last_minute_drift': float(kp[-1] - kp[-1 - last_min]),
            'kd_last_minute_drift': float(kd[-1] - kd[-1 - last_min]),
            'bound_reached': hit}
    growth = float(iae[-1] / iae[0] - 1.0) if len(iae) else float('nan')
    return {'cycles': int(len(iae)), 'cycle_iae_deg_s': [float(x) for x in iae],
            'last_vs_first': growth, 'projection_bound_reached': at_bound, 'axes': axes,
            'accepted': bool(np.isfinite(growth) and growth <= max_growth and not at_bound),
            'max_growth': max_growth}


def acceptance(variant, params, scenario='pulse_10min', plant_params=None, max_growth=0.10,
               seed=None):
    """Fly `params` on the long scenario; return summary() (its 'accepted' is the verdict)."""
    return summary(fly(variant, params, scenario, plant_params, seed=seed), params, max_growth)


def human(out, variant, scenario):
    """Return the few lines a person reads of summary(): IAE growth, gain drift, the verdict."""
    iae = out['cycle_iae_deg_s']
    first, last = (iae[0], iae[-1]) if iae else (float('nan'), float('nan'))
    lines = [f'longrun: {variant} on {scenario}, {out["cycles"]} cycles',
             f'  cycle IAE: first {first:.2f}, last {last:.2f} deg s '
             f'({100 * out["last_vs_first"]:+.1f} %; accepted up to '
             f'{100 * out["max_growth"]:+.0f} %)']
    for axis, a in out['axes'].items():
        bounds = [g for g, hit in a['bound_reached'].items() if hit]
        lines.append(f'  {axis:<5} Kp {a["kp_start"]:.3g} -> {a["kp_end"]:.3g}, Kd '
                     f'{a["kd_start"]:.3g} -> {a["kd_end"]:.3g}; last-minute drift Kp '
                     f'{a["kp_last_minute_drift"]:+.2g}, Kd {a["kd_last_minute_drift"]:+.2g}'
                     + (f'; bound reached: {", ".join(bounds)}' if bounds else ''))
    if out['accepted']:
        verdict = 'ACCEPTED'
    else:
        why = []
        if not out['last_vs_first'] <= out['max_growth']:
            why.append('the cycle IAE grew past the limit')
        if out['projection_bound_reached']:
            why.append('an adaptive gain reached its projection bound')
        verdict = 'NOT ACCEPTED (' + '; '.join(why or ['not finite']) + ')'
    lines.append(f'  verdict: {verdict}')
    return '\n'.join(lines)


def main(argv=None):
    """Fly one controller for the scenario; print a short summary (JSON with --json)."""
    from .outputs import load_parameter_file
    p = argparse.ArgumentParser(prog='python -m quad_tuning.longrun',
                                description=__doc__.split('\n\n')[0].strip())
    p.add_argument('--variant', required=True, choices=cparams.VARIANTS)
    p.add_argument('--params', default=None, help='controller parameter file (ROS YAML)')
    p.add_argument('--scenario', default='pulse_10min')
    p.add_argument('--seed', type=int, default=None, help='sensor noise seed')
    p.add_argument('--noise', choices=('on', 'off'), default=None)
    p.add_argument('--set', nargs='*', default=[], metavar='NAME=VALUE',
                   help='override controller parameters, e.g. roll.sigma_p=0')
    p.add_argument('--json', default=None, metavar='FILE',
                   help="also write the full figures as JSON to FILE ('-': standard output)")
    args = p.parse_args(argv)
    params = load_parameter_file(args.params, 'attitude_controller') if args.params else {}
    for item in args.set:
        name, _, value = item.partition('=')
        params[name] = value if cparams.SPECS[name].kind == 'string' else float(value)
    noise = None if args.noise is None else args.noise == 'on'
    run = fly(args.variant, params, args.scenario, noise=noise, seed=args.seed)
    out = summary(run, params)
    if args.json == '-':
        json.dump(out, sys.stdout, indent=1)
        print()
    elif args.json:
        with open(args.json, 'w') as f:
            json.dump(out, f, indent=1)
            f.write('\n')
    print(human(out, args.variant, args.scenario))
    if args.json and args.json != '-':
        print(f'  figures of every cycle: {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
