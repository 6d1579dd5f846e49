"""
The report's figures (PNG): Figs. 7, 8, 10, 11 of the paper from our runs, and GWO curves.

Each figure answers one question; axes carry units, every line has a legend entry.
A run is a dict: t [K] s, r [K,3] rad, y [K,3] rad, esc [K,4] us, signals {name: [K]}.
"""
import math

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from quad_tuning.report import AXES, LABELS  # noqa: E402

DEG = 180.0 / math.pi


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def attitude_tracking(runs, path):
    """Fig. 7: roll, pitch, yaw of every variant against the setpoint [deg]."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    first = next(iter(runs.values()))
    for i, (ax, name) in enumerate(zip(axes, AXES)):
        ax.plot(first['t'], first['r'][:, i] * DEG, 'k--', lw=1.2, label='setpoint')
        for variant, run in runs.items():
            ax.plot(run['t'], run['y'][:, i] * DEG, lw=1.0, label=LABELS[variant])
        ax.set_ylabel(f'{name} [deg]')
        ax.grid(alpha=0.3)
    axes[0].set_title('Attitude tracking on the pulse scenario (cf. paper Fig. 7)')
    axes[0].legend(fontsize=8, loc='upper right')
    axes[-1].set_xlabel('time [s]')
    return _save(fig, path)


def tracking_errors(runs, path):
    """Fig. 11: tracking error e = r - y per axis for every variant [deg]."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, AXES)):
        for variant, run in runs.items():
            err = np.angle(np.exp(1j * (run['r'][:, i] - run['y'][:, i]))) * DEG
            ax.plot(run['t'], err, lw=1.0, label=LABELS[variant])
        ax.set_ylabel(f'{name} error [deg]')
        ax.grid(alpha=0.3)
    axes[0].set_title('Attitude tracking errors (cf. paper Fig. 11)')
    axes[0].legend(fontsize=8, loc='upper right')
    axes[-1].set_xlabel('time [s]')
    return _save(fig, path)


def esc_commands(runs, path):
    """Fig. 10: the four ESC pulse widths of every variant [us]."""
    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    for m, ax in enumerate(axes):
        for variant, run in runs.items():
            ax.plot(run['t'], run['esc'][:, m], lw=0.8, label=LABELS[variant])
        ax.set_ylabel(f'ESC {m + 1} [us]')
        ax.grid(alpha=0.3)
    axes[0].set_title('ESC commands of all motors (cf. paper Fig. 10)')
    axes[0].legend(fontsize=8, loc='upper right')
    axes[-1].set_xlabel('time [s]')
    return _save(fig, path)


def adaptive_gains(runs, path):
    """Fig. 8: the adaptive input scalings Kp(t), Kd(t) per axis of the adaptive variants."""
    adaptive = {v: r for v, r in runs.items() if v.startswith('adaptive')}
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for i, name in enumerate(AXES):
        for j, gain in enumerate(('kp', 'kd')):
            ax = axes[i, j]
            for variant, run in adaptive.items():
                key = f'{name}.{gain}'
                if key in run['signals']:
                    ax.plot(run['t'], run['signals'][key], lw=1.0, label=LABELS[variant])
            ax.set_ylabel(f'{name} {"Kp" if gain == "kp" else "Kd"}(t) [-]')
            ax.grid(alpha=0.3)
    axes[0, 0].set_title('Adaptive Kp(t) (cf. paper Fig. 8)')
    axes[0, 1].set_title('Adaptive Kd(t)')
    if adaptive:
        axes[0, 0].legend(fontsize=8)
    else:
        axes[0, 0].text(0.5, 0.5, 'no adaptive variant in this run', ha='center',
                        transform=axes[0, 0].transAxes)
    axes[-1, 0].set_xlabel('time [s]')
    axes[-1, 1].set_xlabel('time [s]')
    return _save(fig, path)


def convergence(curves, path):
    """
    GWO convergence: median best-so-far cost per iteration with its IQR band per variant.

    `curves` maps variant -> (iterations [T], median [T], q25 [T], q75 [T]).
    """
    fig, ax = plt.subplots(figsize=(9, 5))
    for variant, (it, med, q25, q75) in curves.items():
        line, = ax.plot(it, med, lw=1.4, label=LABELS.get(variant, variant))
        ax.fill_between(it, q25, q75, color=line.get_color(), alpha=0.2)
    ax.set_yscale('log')
    ax.set_xlabel('GWO iteration')
    ax.set_ylabel('best cost J, Eq. (38) [deg s]')
    ax.set_title('GWO convergence over the runs (median, IQR band)')
    ax.grid(alpha=0.3, which='both')
    ax.legend(fontsize=8)
    return _save(fig, path)


def cost_boxplot(costs, path, title):
    """Box plot of per-trial costs per variant (robustness Monte Carlo)."""
    fig, ax = plt.subplots(figsize=(9, 5))
    names = list(costs)
    ax.boxplot([costs[n] for n in names], showfliers=True)
    ax.set_xticks(range(1, len(names) + 1), [LABELS.get(n, n) for n in names],
                  rotation=15, fontsize=8)
    ax.set_ylabel('cost J, Eq. (38) [deg s]')
    ax.set_yscale('log')
    ax.set_title(title)
    ax.grid(alpha=0.3, axis='y')
    return _save(fig, path)
