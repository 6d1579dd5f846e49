"""
The fit report: parameters +- 95 % CI, residual RMS per axis, recorded vs simulated plot.

Written beside the parameter file: <out>.report.json, <out>.report.md and <out>.fit.png.
"""
import json
from pathlib import Path

import numpy as np

from quad_plant_sim.params import BY_NAME

AXES = ('roll', 'pitch', 'yaw')


def residual_rms(result):
    """Return {axis: {'angle_deg': rms, 'rate_deg_s': rms}} of the fit's window residuals."""
    d = result.pred - result.windows.meas
    d[..., 2] = np.angle(np.exp(1j * d[..., 2]))
    rms = np.degrees(np.sqrt(np.mean(d.reshape(-1, 6) ** 2, axis=0)))
    return {a: {'angle_deg': float(rms[j]), 'rate_deg_s': float(rms[3 + j])}
            for j, a in enumerate(AXES)}


def noise_ratio(residual_rms_by_axis, hold_noise_att_rad):
    """Return the worst axis's angle residual RMS over the attitude noise of the hold."""
    worst = max(r['angle_deg'] for r in residual_rms_by_axis.values())
    return worst / np.degrees(hold_noise_att_rad)


def summary(ident, rec, command, seconds, command_lag_ms=0.0):
    """Return the JSON-able report of an Identification (fitted with that command lag)."""
    res = ident.fit
    return {
        'command': command, 'recording': rec.source, 'samples': rec.n, 'rate_hz': rec.rate_hz,
        'gaps': len(rec.segments) - 1, 'commands_filled': rec.filled_esc, 'link': rec.link,
        'commands_from_board': rec.from_board,
        'disarmed_samples_left_out': list(rec.disarmed_cut),
        'windows': int(len(res.windows.starts)), 'window_samples': int(res.pred.shape[1]),
        'parameters': {n: {'value': float(ident.values[n]), 'ci95': float(ident.ci95[n]),
                           'unit': BY_NAME[n].unit} for n in res.names},
        'at_bound': res.at_bound,
        'sensor.delay_samples': ident.delay, 'command_lag_ms': float(command_lag_ms),
        'normalised_ssr_by_delay': {str(d): float(c) for d, c in ident.costs_by_delay.items()},
        'normalised_ssr_by_command_lag_substeps': {
            str(k): float(c) for k, c in (ident.costs_by_lag or {}).items()},
        'noise_on_hold': {'attitude_rad': ident.sigma[0], 'rate_rad_s': ident.sigma[1],
                          'hold_samples': list(ident.hold) if ident.hold else None,
                          'mean_rotor_speed_rad_s': ident.mean_rotor_speed},
        'noise_parameters': ident.noise_params,
        'residual_rms': residual_rms(res), 'residual_variance_per_dof': res.s2,
        'iterations': res.iterations, 'identify_seconds': round(seconds, 3)}


def markdown(report):
    """Return the report as a short Markdown page."""
    lines = [f"# Identified stand: {report['recording']}", '',
             f"`{report['command']}`", '',
             f"{report['samples']} samples at {report['rate_hz']:g} Hz, {report['windows']} "
             f"windows of {report['window_samples']} samples, sensor delay "
             f"{report['sensor.delay_samples']} sample(s), commands in force "
             f"{report.get('command_lag_ms', 0.0):g} ms after their sample, "
             f"{report['identify_seconds']:.1f} s.",
             '', '| parameter | value | 95 % CI | unit |', '|---|---|---|---|']
    for name, p in report['parameters'].items():
        lines.append(f"| {name} | {p['value']:.5g} | +- {p['ci95']:.2g} | {p['unit']} |")
    n = report['noise_on_hold']
    lines += ['', f"Noise on the hold: attitude {np.degrees(n['attitude_rad']):.3f} deg, rate "
              f"{np.degrees(n['rate_rad_s']):.3f} deg/s (at {n['mean_rotor_speed_rad_s']:.0f} "
              'rad/s mean rotor speed).', '', '| axis | residual RMS angle [deg] | rate [deg/s] |',
              '|---|---|---|']
    for axis, r in report['residual_rms'].items():
        lines.append(f"| {axis} | {r['angle_deg']:.3f} | {r['rate_deg_s']:.3f} |")
    ratio = noise_ratio(report['residual_rms'], n['attitude_rad'])
    lines += ['', f'Worst angle residual / hold noise: {ratio:.2f} '
              '(about 1: the twin explains the flight down to the sensor noise; well above 1: '
              'the stand does something the model lacks, see the figure).']
    if report['at_bound']:
        lines += ['', f"At a bound (check them): {', '.join(report['at_bound'])}"]
    lines += ['', '![recorded vs simulated](' + report.get('figure', '') + ')', '']
    return '\n'.join(lines)


def plot(path, rec, result):
    """Plot recorded vs simulated angles per axis (each window from its own fitted start)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    w = result.windows
    W = result.pred.shape[1]
    fig, axes = plt.subplots(3, 1, figsize=(11, 7.5), sharex=True)
    for j, (ax, axis) in enumerate(zip(axes, AXES)):
        ax.plot(rec.t, np.degrees(rec.att[:, j]), color='0.6', lw=0.8, label='recorded')
        for m, a in enumerate(w.starts):
            t = rec.t[a + w.delay:a + w.delay + W]
            ax.plot(t, np.degrees(result.pred[m, :, j]), color='C1', lw=1.0,
                    label='simulated (per window)' if m == 0 else None)
        ax.set_ylabel(f'{axis} [deg]')
        ax.grid(alpha=0.3)
    axes[0].legend(loc='upper right', fontsize=8)
    axes[-1].set_xlabel('time [s]')
    fig.suptitle('Identification: recorded vs the twin flown from each window start')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(out, rec, ident, command, seconds, command_lag_ms=0.0):
    """Write <out>.report.json, .report.md and .fit.png next to the parameter file."""
    out = Path(out)
    stem = out.with_suffix('')
    fig = stem.with_name(stem.name + '.fit.png')
    plot(fig, rec, ident.fit)
    report = summary(ident, rec, command, seconds, command_lag_ms)
    report['figure'] = fig.name
    stem.with_name(stem.name + '.report.json').write_text(json.dumps(report, indent=2) + '\n')
    stem.with_name(stem.name + '.report.md').write_text(markdown(report))
    return report
