"""The report's figures: units on Fig. 8, a λ(t) column when recorded, legends off the data."""
import numpy as np

from quad_experiments import figures


def runs(with_lam):
    t = np.arange(0, 4, 0.02)
    r = np.zeros((t.size, 3))
    r[t >= 1.0, 0] = np.radians(15)
    out = {}
    for k, v in enumerate(('adaptive_it2_fopid', 'adaptive_it2_nl_fopid', 'pid')):
        sig = {f'{a}.{g}': 1.0 + k + 0.1 * np.sin(t) for a in ('roll', 'pitch', 'yaw')
               for g in ('kp', 'kd') + (('lam',) if with_lam else ())}
        out[v] = {'t': t, 'r': r, 'y': r * (1 - np.exp(-5 * t))[:, None], 'signals': sig,
                  'esc': 1500 + np.zeros((t.size, 4)) + k}
    return out


def test_fig8_units_and_lambda_column():
    fig = figures.adaptive_gains_figure(runs(False))
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert fig.axes[0].get_ylabel() == 'roll Kp(t) [1/rad]'
    assert fig.axes[1].get_ylabel() == 'roll Kd(t) [s/rad]'
    assert not any('λ' in label for label in labels) and len(fig.axes) == 6
    fig = figures.adaptive_gains_figure(runs(True))
    assert len(fig.axes) == 9 and fig.axes[2].get_ylabel() == 'roll λ(t) [-]'
    assert len(fig.axes[2].get_lines()) == 2          # the two adaptive variants


def test_fig7_10_11_one_legend_below_the_data_zoom_and_small_multiples(tmp_path):
    data = runs(False)
    fig7 = figures.full_and_zoom_figure(data, 't', '[deg]', lambda r, i: r['y'][:, i], True)
    fig10 = figures.esc_figure(data)
    for fig in (fig7, fig10, figures.adaptive_gains_figure(data)):
        assert all(ax.get_legend() is None for ax in fig.axes)     # nothing over the data
        assert len(fig.legends) == 1
    lo, hi = fig7.axes[1].get_xlim()                  # roll's zoom: around the 1 s step
    assert lo < 1.0 < hi and hi - lo < 2.0
    assert len(fig10.axes) == len(data)               # one panel per variant
    for make in (figures.attitude_tracking, figures.tracking_errors, figures.esc_commands,
                 figures.adaptive_gains):
        assert make(data, tmp_path / f'{make.__name__}.png').stat().st_size > 0


def test_zoom_window_is_around_the_first_step():
    run = runs(False)['pid']
    t0, t1 = figures._zoom_window(run, 0)
    assert t0 < 1.0 < t1 and t1 - t0 < 2.0
    assert figures._zoom_window(run, 1) == (0.0, 1.5)    # no step on pitch: the start
