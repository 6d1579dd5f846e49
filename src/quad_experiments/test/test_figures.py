"""The report's figures: units, the scenario in titles, variants told apart, the refinement."""
import numpy as np

from quad_experiments import figures


def runs(with_lam):
    t = np.arange(0, 4, 0.02)
    r = np.zeros((t.size, 3))
    r[t >= 1.0, 0] = np.radians(15)
    out = {}
    for k, v in enumerate(('adaptive_it2_fopid', 'adaptive_it2_nl_fopid', 'pid', 'it2_fopid',
                           'it2_nl_fopid')):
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
    # <axis>.lam is the sliding-surface slope of Eq. (20) [1/s], not the fractional order
    assert len(fig.axes) == 9 and fig.axes[2].get_ylabel() == 'roll λ(t) [1/s]'
    assert fig.axes[2].get_title() == 'Sliding-surface slope λ(t), Eq. (20)'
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


def test_fig7_11_five_variants_told_apart_pid_underneath():
    data = runs(False)
    fig = figures.full_and_zoom_figure(data, 't', '[deg]', lambda r, i: r['y'][:, i], True)
    full, zoom = fig.axes[0], fig.axes[1]
    lines = {ln.get_label(): ln for ln in full.get_lines() if ln.get_label() != 'setpoint'}
    assert len(lines) == 5

    def dash(ln):        # matplotlib keeps the on/off pattern of a line style here
        offset, pattern = ln._unscaled_dash_pattern
        return tuple(pattern) if pattern else None
    assert len({ln.get_color() for ln in lines.values()}) == 5
    assert len({dash(ln) for ln in lines.values()}) == 4      # PID and it2_fopid solid
    assert len({ln.get_linewidth() for ln in lines.values()}) >= 4
    pid = lines['PID baseline (not in the paper)']
    assert pid.get_zorder() < min(ln.get_zorder() for ln in lines.values() if ln is not pid)
    assert pid.get_linewidth() == max(ln.get_linewidth() for ln in lines.values())
    # the zooms carry a distinct marker per variant
    markers = {ln.get_marker() for ln in zoom.get_lines() if ln.get_label() != 'setpoint'}
    assert len(markers) == 5


def test_titles_name_the_scenario_and_fig10_names_the_quantity():
    data = runs(True)
    fig7 = figures.full_and_zoom_figure(data, 'Attitude tracking on the hold scenario', '[deg]',
                                        lambda r, i: r['y'][:, i], True)
    assert 'hold' in fig7.axes[0].get_title()
    fig10 = figures.esc_figure(data, 'hold')
    assert 'on the hold scenario' in fig10._suptitle.get_text()
    assert all(ax.get_ylabel() == 'ESC pulse width [µs]' for ax in fig10.axes)
    fig8 = figures.adaptive_gains_figure(data, 'hold')
    assert 'on the hold scenario' in fig8.axes[0].get_title()


def test_convergence_ends_after_the_refinement():
    it = np.arange(1, 11)
    curves = {'it2_fopid': (it, np.linspace(60, 34.7, 10), np.full(10, 30.0), np.full(10, 40.0)),
              'pid': (it, np.linspace(50, 27.6, 10), np.full(10, 27.0), np.full(10, 28.0))}
    refined = {'it2_fopid': {'gwo_best': 26.5, 'refined': 24.3},
               'pid': {'gwo_best': 27.5, 'refined': 27.4}}
    fig = figures.convergence_figure(curves, refined)
    ax = fig.axes[0]
    ends = {}
    for ln in ax.get_lines():
        x, y = ln.get_xdata(), ln.get_ydata()
        if len(x) and x[-1] > 10:                       # drawn after the last GWO iteration
            ends[ln.get_color()] = (float(x[-1]), float(y[-1]))
    assert sorted(round(y, 1) for _, y in ends.values()) == [24.3, 27.4]
    assert 'refinement' in ax.get_xlabel()
