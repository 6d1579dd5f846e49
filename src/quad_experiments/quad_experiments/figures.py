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

from quad_experiments.report import AXES, LABELS  # noqa: E402

DEG = 180.0 / math.pi

# Figs. 7 and 11: five variants whose curves nearly coincide. Each has its own colour, line
# style and width, and a marker in the zooms; the wide pale PID is drawn first (underneath) and
# the thin fuzzy variants over it, so no variant hides another.
STYLES = {
    'pid': {'color': '0.6', 'ls': '-', 'lw': 3.2, 'marker': 'o', 'zorder': 2},
    'it2_fopid': {'color': 'tab:blue', 'ls': '-', 'lw': 1.8, 'marker': 's', 'zorder': 3},
    'it2_nl_fopid': {'color': 'tab:orange', 'ls': (0, (5, 2)), 'lw': 1.5, 'marker': '^',
                     'zorder': 4},
    'adaptive_it2_fopid': {'color': 'tab:green', 'ls': (0, (3, 1, 1, 1)), 'lw': 1.3,
                           'marker': 'D', 'zorder': 5},
    'adaptive_it2_nl_fopid': {'color': 'tab:red', 'ls': (0, (1, 1)), 'lw': 1.3, 'marker': 'v',
                              'zorder': 6},
}
DRAW_ORDER = tuple(STYLES)


def draw_order(runs):
    """Return the variants of `runs` in drawing order (PID first, underneath; unknown last)."""
    return sorted(runs, key=lambda v: DRAW_ORDER.index(v) if v in DRAW_ORDER else len(STYLES))


def _line_style(variant, k, zoom, n_samples):
    """Return plot keywords of a variant; in a zoom, markers offset per variant."""
    style = dict(STYLES.get(variant, {'lw': 1.0, 'zorder': 7}))
    marker = style.pop('marker', None)
    if zoom and marker:
        every = max(1, n_samples // 12)
        style.update(marker=marker, markersize=4.5, markevery=(k * every // 5, every),
                     markerfacecolor='none' if variant == 'pid' else style.get('color'))
    return style


def _on(scenario):
    """Return ' on the <scenario> scenario' (or '' when unknown) for a title."""
    return f' on the {scenario} scenario' if scenario else ''


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _zoom_window(run, axis, before=0.2, after=1.3):
    """Return (t0, t1) [s] around the first setpoint change of `axis` (else the first 2 s)."""
    r = run['r'][:, axis]
    change = np.flatnonzero(np.abs(np.diff(r)) > 1e-9)
    t = run['t']
    if change.size == 0:
        return float(t[0]), float(t[0]) + before + after
    tc = float(t[change[0] + 1])
    return tc - before, tc + after


def _legend_below(fig, axes, ncol=3, source=None):
    """One legend for the figure, below the plots (never over the data), from `source`."""
    handles, labels = (axes.flat[0] if source is None else source).get_legend_handles_labels()
    fig.legend(handles, labels, loc='lower center', ncol=ncol, fontsize=8, frameon=False)


def save(fig, path):
    """Save a figure at `path` (110 dpi), close it and return the path."""
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


_saved = save


def _full_and_zoom(runs, path, title, ylabel, series, setpoint):
    """Rows per axis: the whole episode (left) and a zoom on its first step (right)."""
    return _saved(full_and_zoom_figure(runs, title, ylabel, series, setpoint), path)


def full_and_zoom_figure(runs, title, ylabel, series, setpoint):
    """Return the figure of _full_and_zoom (one legend below the axes) without saving it."""
    fig, axes = plt.subplots(3, 2, figsize=(12, 8.5), gridspec_kw={'width_ratios': (2.2, 1)})
    first = next(iter(runs.values()))
    for i, name in enumerate(AXES):
        # yaw holds 0: zoom where roll steps, to see what the roll step does to yaw
        t0, t1 = _zoom_window(first, i if i < 2 else 0)
        for j, ax in enumerate(axes[i]):
            if setpoint:
                ax.plot(first['t'], first['r'][:, i] * DEG, 'k--', lw=1.2, label='setpoint')
            n_zoom = int(np.count_nonzero((first['t'] >= t0) & (first['t'] <= t1)))
            for k, variant in enumerate(draw_order(runs)):
                run = runs[variant]
                ax.plot(run['t'], series(run, i), label=LABELS.get(variant, variant),
                        **_line_style(variant, k, j == 1, n_zoom))
            ax.grid(alpha=0.3)
            if j == 1:
                ax.set_xlim(t0, t1)
                ax.set_title(f'zoom {t0:.1f}-{t1:.1f} s', fontsize=9)
                _fit_y(ax, runs, series, i, t0, t1, first if setpoint else None)
        axes[i, 0].set_ylabel(f'{name} {ylabel}')
    axes[0, 0].set_title(title)
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    _legend_below(fig, axes, source=axes[0, 1])        # the zoom's lines carry the markers
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def _fit_y(ax, runs, series, i, t0, t1, setpoint_run):
    vals = []
    for run in runs.values():
        m = (run['t'] >= t0) & (run['t'] <= t1)
        vals.append(series(run, i)[m])
    if setpoint_run is not None:
        m = (setpoint_run['t'] >= t0) & (setpoint_run['t'] <= t1)
        vals.append(setpoint_run['r'][m, i] * DEG)
    v = np.concatenate(vals) if vals else np.zeros(1)
    v = v[np.isfinite(v)]
    if v.size:
        lo, hi = float(v.min()), float(v.max())
        pad = 0.08 * max(hi - lo, 1e-3)
        ax.set_ylim(lo - pad, hi + pad)


def attitude_tracking(runs, path, scenario=None):
    """Fig. 7: roll, pitch, yaw of every variant against the setpoint [deg], with zooms."""
    return _full_and_zoom(runs, path, f'Attitude tracking{_on(scenario)} (cf. paper Fig. 7)',
                          '[deg]', lambda run, i: run['y'][:, i] * DEG, True)


def tracking_errors(runs, path, scenario=None):
    """Fig. 11: tracking error e = r - y per axis for every variant [deg], with zooms."""
    def err(run, i):
        return np.angle(np.exp(1j * (run['r'][:, i] - run['y'][:, i]))) * DEG
    return _full_and_zoom(runs, path, f'Attitude tracking errors{_on(scenario)} (cf. paper '
                          'Fig. 11)', 'error [deg]', err, False)


def esc_commands(runs, path, scenario=None):
    """Fig. 10: the four ESC pulse widths [µs], one panel per variant (small multiples)."""
    return _saved(esc_figure(runs, scenario), path)


def esc_figure(runs, scenario=None):
    """Return the Fig. 10 figure without saving it."""
    n = max(1, len(runs))
    fig, axes = plt.subplots(n, 1, figsize=(10, 1.9 * n + 1.2), sharex=True, sharey=True,
                             squeeze=False)
    for ax, (variant, run) in zip(axes[:, 0], runs.items()):
        for m in range(4):
            ax.plot(run['t'], run['esc'][:, m], lw=0.8, label=f'ESC {m + 1}')
        ax.set_title(LABELS[variant], fontsize=9, loc='left')
        ax.set_ylabel('ESC pulse width [µs]')
        ax.grid(alpha=0.3)
    fig.suptitle(f'ESC commands of all motors{_on(scenario)} (cf. paper Fig. 10)', fontsize=11)
    axes[-1, 0].set_xlabel('time [s]')
    _legend_below(fig, axes, ncol=4)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


# `<axis>.lam` on /controller/state is the sliding-surface slope λ(t) of S = ė + λ e
# (Eq. 20, fuzzy-adapted [I-8]), not the fractional order (also named lam in the gains).
GAIN_UNITS = {'kp': ('Kp', '1/rad'), 'kd': ('Kd', 's/rad'), 'lam': ('λ', '1/s')}


def adaptive_gains(runs, path, scenario=None):
    """
    Fig. 8: the adaptive input scalings Kp(t) [1/rad], Kd(t) [s/rad] per axis.

    A third column shows the sliding-surface slope λ(t) [1/s] (Eq. 20) when the runs carry
    `<axis>.lam`.
    """
    return _saved(adaptive_gains_figure(runs, scenario), path)


def adaptive_gains_figure(runs, scenario=None):
    """Return the Fig. 8 figure (see adaptive_gains) without saving it."""
    adaptive = {v: r for v, r in runs.items() if v.startswith('adaptive')}
    gains = ['kp', 'kd']
    if any(f'{a}.lam' in r['signals'] for r in adaptive.values() for a in AXES):
        gains.append('lam')
    fig, axes = plt.subplots(3, len(gains), figsize=(5.5 * len(gains), 8), sharex=True,
                             squeeze=False)
    for i, name in enumerate(AXES):
        for j, gain in enumerate(gains):
            ax = axes[i, j]
            for variant, run in adaptive.items():
                key = f'{name}.{gain}'
                if key in run['signals']:
                    ax.plot(run['t'], run['signals'][key], lw=1.0, label=LABELS[variant])
            label, unit = GAIN_UNITS[gain]
            ax.set_ylabel(f'{name} {label}(t) [{unit}]')
            ax.grid(alpha=0.3)
    axes[0, 0].set_title(f'Adaptive Kp(t){_on(scenario)} (cf. paper Fig. 8)', fontsize=10)
    axes[0, 1].set_title('Adaptive Kd(t)')
    if 'lam' in gains:
        axes[0, 2].set_title('Sliding-surface slope λ(t), Eq. (20)')
    if adaptive:
        _legend_below(fig, axes, ncol=2)
    else:
        axes[0, 0].text(0.5, 0.5, 'no adaptive variant in this run', ha='center',
                        transform=axes[0, 0].transAxes)
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def convergence(curves, path, refined=None):
    """
    GWO convergence and the refinement after it, per variant.

    `curves` maps variant -> (iterations [T], median [T], q25 [T], q75 [T]) of the GWO runs'
    best-so-far cost (median, IQR band). `refined` maps variant -> {'gwo_best': the best run's
    final GWO cost, 'refined': the training cost of the set the tuner chose after its
    refinement stage}; drawn after the last iteration (the stage that makes the table's
    numbers), so a variant's curve ends where the table has it.
    """
    return _save(convergence_figure(curves, refined), path)


def convergence_figure(curves, refined=None):
    """Return the figure of `convergence` without saving it."""
    refined = refined or {}
    fig, ax = plt.subplots(figsize=(9.5, 5.2))
    t_end = max((float(c[0][-1]) for c in curves.values()), default=1.0)
    stage = max(3.0, 0.15 * t_end)
    for variant in draw_order(curves):
        it, med, q25, q75 = curves[variant]
        style = STYLES.get(variant, {})
        color, ls = style.get('color'), style.get('ls', '-')
        line, = ax.plot(it, med, lw=1.6, ls=ls, color=color, label=LABELS.get(variant, variant))
        ax.fill_between(it, q25, q75, color=line.get_color(), alpha=0.15)
        if variant in refined:
            r = refined[variant]
            x = [float(it[-1]), t_end + 0.2 * stage, t_end + stage]
            ax.plot(x, [float(med[-1]), r['gwo_best'], r['refined']], ls=':', lw=1.4,
                    color=line.get_color())
            ax.plot(x[1], r['gwo_best'], 'o', mfc='none', color=line.get_color())
            ax.plot(x[2], r['refined'], style.get('marker', 'o'), ms=7, color=line.get_color())
    if refined:
        ax.axvspan(t_end, t_end + 1.1 * stage, color='0.92', zorder=0)
        ax.text(t_end + 0.55 * stage, 0.97, 'refinement', transform=ax.get_xaxis_transform(),
                ha='center', va='top', fontsize=8)
        ax.plot([], [], 'o', mfc='none', color='0.3', label="best run's GWO end")
        ax.plot([], [], 's', color='0.3', label='after refinement (the chosen set)')
    ax.set_yscale('log')
    ax.set_xlabel('GWO iteration, then the refinement stage')
    ax.set_ylabel('best cost J, Eq. (38) [deg s] (training seeds)')
    ax.set_title('GWO convergence over the runs (median, IQR band) and the refinement')
    ax.grid(alpha=0.3, which='both')
    ax.legend(fontsize=8)
    return fig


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
