"""
The Foxglove layout of the stand (config/foxglove/stand_layout.json), built with foxglove.layouts.

`python -m quad_logging.live_layout` writes it (`--check`: exit 1 if the committed file differs).
The panels are described with foxglove-sdk's layout model; the file is written in the format
the Foxglove app exports and imports (Layouts -> Import from file...): panels by id
("<type>!<name>") in configById, a binary split tree in "layout".
Panels: attitude vs setpoint for roll, pitch and yaw [deg]; the four ESC pulses [us]; the
adaptive gains Kp(t), Kd(t) per axis; link health (frames lost, CRC errors, telemetry age,
command echo) with the /diagnostics summary; the stand in 3D (world -> stand transform).
Every path names a channel the live view serves (quad_logging.live_feed).
"""
import argparse
import json
import sys

import foxglove.layouts as fl

from quad_attitude_control import interface as itf
from quad_attitude_control.paths import config_dir
from quad_logging import live_feed as feed

COLORS = ('#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b')


def _plot(title, series, y_label):
    paths = [fl.PlotSeries(value=path, label=label, color=COLORS[i % len(COLORS)])
             for i, (path, label) in enumerate(series)]
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=paths, show_legend=True, y_axis_label=y_label, time_window_mode='sliding',
        following_view_width=30.0))


def attitude_plots():
    """Return one plot per axis: the attitude and the setpoint in effect [deg]."""
    return [_plot(f'{axis}: attitude vs setpoint', [
        (f'{feed.ATTITUDE_DEG_TOPIC}.{axis}', axis),
        (f'{feed.ATTITUDE_DEG_TOPIC}.{axis}_setpoint', f'{axis} setpoint')], 'deg')
        for axis in itf.AXES]


def esc_plot():
    """Return the plot of the four ESC pulse widths of /esc_command [us]."""
    return _plot('ESC pulses', [(f'{itf.absolute(itf.ESC_TOPIC)}.effort[{m}]', name)
                                for m, name in enumerate(itf.ESC_NAMES)], 'us')


def gains_plot():
    """Return the plot of the adaptive gains Kp(t), Kd(t) of each axis (/controller/state)."""
    return _plot('adaptive gains', [(f'{feed.CONTROLLER_TOPIC}.{axis}_{g}', f'{axis} {g}')
                                    for axis in itf.AXES for g in ('kp', 'kd')], 'gain')


def link_plot():
    """Return the plot of the serial link's losses and delays (serial_bridge /diagnostics)."""
    keys = ('frames_lost', 'crc_errors', 'sequence_gaps', 'telemetry_age_ms',
            'command_echo_ms_median')
    return _plot('link health', [(f'{feed.LINK_TOPIC}.{k}', k) for k in keys], 'count / ms')


def _split(direction, panels):
    return fl.SplitContainer(direction=direction,
                             items=[fl.SplitItem(content=p) for p in panels])


def layout():
    """Return the stand's layout."""
    stand = fl.ThreeDeePanel(title='stand', config=fl.ThreeDeeConfig(
        fixed_frame=feed.WORLD_FRAME, follow_tf=itf.FRAME_ID))
    diagnostics = fl.DiagnosticsSummaryPanel(
        title='diagnostics', config=fl.DiagnosticsSummaryConfig(
            topic_to_render=itf.absolute(itf.DIAGNOSTICS_TOPIC), sort_by_level=True))
    return fl.Layout(content=_split('column', [
        _split('row', attitude_plots()),
        _split('row', [esc_plot(), gains_plot(), stand]),
        _split('row', [link_plot(), diagnostics]),
    ]))


# foxglove.layouts panel types -> the app's panel type ids
APP_PANEL_TYPES = {'Plot': 'Plot', 'ThreeDee': '3D', 'DiagnosticsSummary': 'DiagnosticSummary'}


def app_layout(model):
    """
    Return the app's layout document of a foxglove.layouts model (a dict of its JSON).

    An n-way split becomes nested two-way splits (splitPercentage: the first item's share);
    a panel's title goes in its config as foxglovePanelTitle; plot series get the fields an
    exported layout carries (enabled, timestampMethod: receiveTime).
    """
    config_by_id = {}

    def panel(node):
        kind = APP_PANEL_TYPES[node['panelType']]
        title = node.get('title', kind)
        panel_id = f"{kind}!{''.join(c if c.isalnum() else '_' for c in title)}"
        config = dict(node.get('config', {}))
        if kind == 'Plot':
            config['paths'] = [dict(p, enabled=True, timestampMethod='receiveTime')
                               for p in config.get('paths', [])]
        config['foxglovePanelTitle'] = title
        config_by_id[panel_id] = config
        return panel_id

    def tree(node):
        if node['type'] == 'panel':
            return panel(node)
        items = node['items']
        if len(items) == 1:
            return tree(items[0]['content'])
        total = sum(i['proportion'] for i in items)
        return {'direction': node['direction'], 'first': tree(items[0]['content']),
                'second': tree(dict(node, items=items[1:])),
                'splitPercentage': round(100.0 * items[0]['proportion'] / total, 3)}

    root = tree(model['content'])
    return {'configById': config_by_id, 'globalVariables': {}, 'userNodes': {},
            'playbackConfig': {'speed': 1.0}, 'layout': root}


def layout_text():
    """Return the layout as the committed file holds it (indented JSON, newline at the end)."""
    return json.dumps(app_layout(json.loads(layout().to_json())), indent=2) + '\n'


def main(argv=None):
    """Write config/foxglove/stand_layout.json (or check it with --check)."""
    parser = argparse.ArgumentParser(prog='python -m quad_logging.live_layout',
                                     description=__doc__.splitlines()[1])
    parser.add_argument('--out', default=str(config_dir() / 'foxglove' / 'stand_layout.json'))
    parser.add_argument('--check', action='store_true',
                        help='exit 1 if the file differs from the generated layout')
    args = parser.parse_args(argv)
    from pathlib import Path
    out = Path(args.out)
    text = layout_text()
    if args.check:
        same = out.exists() and out.read_text() == text
        fix = 'differs: run python -m quad_logging.live_layout'
        print(f'{out}: {"up to date" if same else fix}')
        return 0 if same else 1
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
