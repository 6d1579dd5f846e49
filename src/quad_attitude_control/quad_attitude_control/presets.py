"""
Write the controller presets of config/controller from params.py and the paper's Table 4.

    python -m quad_attitude_control.presets [config/controller]
writes defaults.yaml (every parameter at its params.py default) and one file per variant.
The four fuzzy presets are the paper's printed Table 4 values with [I-2] (the rows labelled
sigma hold the centres, the rows labelled c the widths) and [I-3] (sigma_lower = sigma_upper/2).
Table 4 gives no initial K_p, K_d for the adaptive variants: the non-adaptive variant's rows
are used. Table 4 prints only two K31..lambda rows for adaptive IT2-FLC + nonlinear FOPID
(labelled Pitch, Yaw under a header labelled Roll): they are taken as roll and pitch, and yaw
reuses the IT2-FLC + nonlinear FOPID yaw row. These are the paper's values for the paper's
plant; our stand model needs its own tuning (GWO, quad_tuning). The PID preset was tuned by
hand on the stand model of test/test_pid_stand.py (15 deg pulses, one sample of delay).
"""
import sys
from pathlib import Path

import yaml

from . import gain_sources
from . import params as prm

AXES = prm.AXES
_FOPID = ('kp', 'kd', 'k1', 'k2', 'k3', 'mu', 'lam')
_NL = ('kp', 'kd', 'k11', 'k12', 'alpha1', 'beta1', 'k21', 'k22', 'alpha2', 'beta2',
       'k31', 'k32', 'alpha3', 'beta3', 'mu', 'lam')
_AD = ('gamma_p', 'gamma_d', 'lambda_s', 'k1', 'k2', 'k3', 'mu', 'lam')
_ADNL = ('gamma_p', 'gamma_d', 'lambda_s', 'k11', 'k12', 'alpha1', 'beta1', 'k21', 'k22',
         'alpha2', 'beta2', 'k31', 'k32', 'alpha3', 'beta3', 'mu', 'lam')

TABLE4 = {
    'it2_fopid': (_FOPID, {
        'roll': (1.7, 2.1, 3.4, 0.51, 1.3, 1.2, 0.8),
        'pitch': (5.8, 2.9, 8.1, 1.12, 1.9, 1.1, 0.9),
        'yaw': (1.8, 2.4, 12.7, 0.08, 0.7, 1.9, 0.7)},
        ([0.18, 0.16, 0.15, 0.16, 0.16, 0.16, 0.17], [0.17, 0.16, 0.15, 0.16, 0.15, 0.17, 0.16]),
        ([-1, -0.61, -0.31, 0, 0.31, 0.62, 1], [-1, -0.64, -0.35, 0, 0.34, 0.63, 1])),
    'it2_nl_fopid': (_NL, {
        'roll': (1.5, 1.8, 2.9, 0.04, 2.7, 5.8, 0.4, 0.01, 0.1, 0.2, 1.4, 0.03, 0.8, 1.2, 1.1,
                 0.9),
        'pitch': (5.6, 2.6, 7.6, 0.21, 3.4, 5.6, 1.1, 0.02, 0.3, 0.4, 1.7, 0.06, 1.1, 1.3, 1.3,
                  0.9),
        'yaw': (1.9, 2.5, 10.9, 1.5, 4.9, 5.9, 0.06, 0.01, 0.1, 0.1, 0.6, 0.02, 0.2, 0.9, 1.8,
                0.6)},
        ([0.17, 0.15, 0.15, 0.16, 0.16, 0.15, 0.17], [0.17, 0.16, 0.16, 0.17, 0.15, 0.17, 0.17]),
        ([-1, -0.60, -0.31, 0, 0.31, 0.59, 1], [-1, -0.62, -0.33, 0, 0.32, 0.61, 1])),
    'adaptive_it2_fopid': (_AD, {
        'roll': (17.2, 0.1, 8, 4.3, 0.48, 1.1, 1.0, 0.9),
        'pitch': (25.1, 0.7, 6, 6.8, 1.01, 1.6, 1.3, 0.7),
        'yaw': (13.8, 6, 4, 11.4, 0.09, 0.8, 1.6, 0.5)},
        ([0.17, 0.16, 0.15, 0.16, 0.16, 0.15, 0.17], [0.18, 0.16, 0.15, 0.16, 0.15, 0.16, 0.18]),
        ([-1, -0.58, -0.31, 0, 0.30, 0.59, 1], [-1, -0.60, -0.32, 0, 0.30, 0.60, 1])),
    'adaptive_it2_nl_fopid': (_ADNL, {
        'roll': (15.4, 0.2, 6, 2.7, 0.03, 2.4, 5.1, 0.3, 0.01, 0.1, 0.1, 1.2, 0.02, 0.5, 0.9,
                 1.3, 0.6),
        'pitch': (23.1, 0.6, 5, 7.1, 0.24, 3.1, 4.9, 0.9, 0.01, 0.2, 0.2, 1.5, 0.04, 0.8, 0.8,
                  1.1, 0.8),
        'yaw': (9.8, 5.3, 3, 11.1, 1.2, 4.5, 5.2, 0.04, 0.01, 0.1, 0.1, 0.6, 0.02, 0.2, 0.9,
                1.8, 0.6)},
        ([0.15, 0.15, 0.15, 0.16, 0.15, 0.15, 0.15], [0.16, 0.15, 0.15, 0.16, 0.15, 0.16, 0.15]),
        ([-1, -0.58, -0.30, 0, 0.30, 0.58, 1], [-1, -0.59, -0.31, 0, 0.30, 0.58, 1])),
}
# Initial K_p, K_d of the adaptive variants (not printed): the non-adaptive rows.
_INITIAL = {'adaptive_it2_fopid': 'it2_fopid', 'adaptive_it2_nl_fopid': 'it2_nl_fopid'}
PID = {'roll': (0.8, 0.3, 0.12), 'pitch': (0.8, 0.3, 0.12), 'yaw': (0.8, 0.3, 0.15)}


def preset(variant):
    """Return the parameter dict of a variant: only the names its preset sets."""
    out = {'variant': variant}
    if variant == 'pid':
        for axis, (kp, ki, kd) in PID.items():
            out.update({f'{axis}.pid_kp': kp, f'{axis}.pid_ki': ki, f'{axis}.pid_kd': kd})
        return out
    fields, rows, widths, centres = TABLE4[variant]
    if variant in _INITIAL:
        base_fields, base_rows = TABLE4[_INITIAL[variant]][:2]
        for axis in AXES:
            out[f'{axis}.kp'] = float(base_rows[axis][base_fields.index('kp')])
            out[f'{axis}.kd'] = float(base_rows[axis][base_fields.index('kd')])
    for axis in AXES:
        out.update({f'{axis}.{f}': float(x) for f, x in zip(fields, rows[axis])})
        for k, v in enumerate(('v1', 'v2')):
            out[f'{axis}.mf_{v}_centers'] = [float(c) for c in centres[k]]
            out[f'{axis}.mf_{v}_sigma_upper'] = [float(s) for s in widths[k]]
            out[f'{axis}.mf_{v}_sigma_lower'] = [round(s / 2.0, 6) for s in widths[k]]
    return out


_HEADER = {
    'defaults': '# Every /attitude_controller parameter at its default (from params.py).',
    'pid': '# PID baseline, tuned by hand on the stand model (test/test_pid_stand.py).',
}
_PAPER = ('# The paper\'s printed Table 4 values for {v}, with [I-2] (rows swapped) and\n'
          '# [I-3] (sigma_lower = sigma_upper / 2). Tuned for the paper\'s plant, not ours:\n'
          '# our stand model needs its own tuning (GWO). See presets.py for the rows chosen.')


def write(folder):
    """Write defaults.yaml and <variant>.yaml into `folder`; return the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {'defaults': {k: (list(v) if isinstance(v, list) else v)
                          for k, v in prm.defaults().items()}}
    # Where a switch finds a variant's gains (gain_sources; gains_file is the node's to set).
    files['defaults'][gain_sources.SEARCH_PATH_SPEC.name] = gain_sources.DEFAULT_SEARCH_PATH
    files.update({v: preset(v) for v in prm.VARIANTS})
    paths = []
    for name, values in files.items():
        reason = prm.check_all(prm.complete(
            {k: v for k, v in values.items() if k not in gain_sources.SPECS}))
        assert reason is None, reason
        head = _HEADER.get(name) or _PAPER.format(v=name)
        body = yaml.safe_dump({'attitude_controller': {'ros__parameters': values}},
                              sort_keys=False, default_flow_style=None, width=99)
        path = folder / f'{name}.yaml'
        path.write_text(head + '\n' + body)
        paths.append(path)
    return paths


if __name__ == '__main__':
    from .paths import config_dir
    target = sys.argv[1] if len(sys.argv) > 1 else config_dir() / 'controller'
    for p in write(target):
        print(p)
