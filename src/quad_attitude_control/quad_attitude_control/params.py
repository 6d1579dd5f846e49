"""
The single table of every controller parameter: name, type, default, range, unit, description.

Names are flat, dotted, ROS style: global names (``variant``, ``rate_hz``, ``esc_min_us`` ...)
and per-axis names ``<axis>.<field>`` for axis in roll, pitch, yaw (``roll.k1``,
``pitch.mf_v1_centers`` ...). The node declares exactly these, the presets in config/controller
use exactly these, and `pack.pack_params` turns a dict of them into the packed array of the
kernel. Defaults: Table 2 of the paper for the stand and motor constants, the IT2-FLC+FOPID
rows of Table 4 for the fuzzy gains, Table 4's IT2-FLC+FOPID MFs with [I-2] (rows swapped) and
[I-3] (sigma_lower = sigma_upper/2), and the hand-tuned PID of config/controller/pid.yaml.
"""
import math
from dataclasses import dataclass

AXES = ('roll', 'pitch', 'yaw')
LAMBDA_MODES = ('fuzzy', 'fixed')
VARIANTS = ('it2_fopid', 'it2_nl_fopid', 'adaptive_it2_fopid', 'adaptive_it2_nl_fopid', 'pid')
N_SETS = 7
GRAVITY = 9.81
MASS_KG = 0.68


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: kind is 'double', 'int', 'string' or 'double_array' (7 elements)."""

    name: str
    kind: str
    default: object
    lo: float
    hi: float
    unit: str
    description: str
    positive: bool = False

    def text(self):
        """Return the description with its unit and range, as the node's descriptor shows it."""
        unit = f' [{self.unit}]' if self.unit else ''
        rng = '' if self.kind == 'string' else f' Range {self.lo:g} .. {self.hi:g}.'
        return f'{self.description}{unit}.{rng}'


_INF = 1e9
_CENTERS_V1 = [-1.0, -0.61, -0.31, 0.0, 0.31, 0.62, 1.0]
_CENTERS_V2 = [-1.0, -0.64, -0.35, 0.0, 0.34, 0.63, 1.0]
_SIGMA_V1 = [0.18, 0.16, 0.15, 0.16, 0.16, 0.16, 0.17]
_SIGMA_V2 = [0.17, 0.16, 0.15, 0.16, 0.15, 0.17, 0.16]

# Global parameters: (name, kind, default, lo, hi, unit, description).
_GLOBAL = [
    ('variant', 'string', 'pid', 0, 0, '',
     'Control law: ' + ', '.join(VARIANTS)),
    ('rate_hz', 'double', 50.0, 1.0, 2000.0, 'Hz', 'Loop rate; one step per attitude sample'),
    ('base_thrust_n', 'double', MASS_KG * GRAVITY, 0.0, 50.0, 'N',
     'Collective thrust U1 of Eq. (3); m*g puts the stand at hover'),
    ('arm_length_m', 'double', 0.17, 0.01, 2.0, 'm', 'Arm length L (Table 2)'),
    ('thrust_coeff', 'double', 1.34e-5, 1e-9, 1.0, 'N s^2', 'Thrust constant b (Table 2)'),
    ('drag_coeff', 'double', 5.8e-7, 1e-10, 1.0, 'N m s^2', 'Drag constant d (Table 2)'),
    ('motor_k_tm', 'double', 0.025, 1e-6, 10.0, 'N m/A', 'Motor torque constant K_tm (Table 2)'),
    ('motor_k_em', 'double', 0.025, 1e-6, 10.0, 'V s/rad',
     'Motor electrical constant K_em (Table 2)'),
    ('motor_r_m', 'double', 0.1, 1e-6, 100.0, 'ohm', 'Motor winding resistance R_m (Table 2)'),
    ('battery_v', 'double', 16.8, 1.0, 100.0, 'V', 'Battery voltage (4S full)'),
    ('esc_duty0_us', 'double', 1000.0, 500.0, 2500.0, 'us', 'Pulse width of duty 0'),
    ('esc_duty1_us', 'double', 2000.0, 500.0, 2500.0, 'us', 'Pulse width of duty 1'),
    ('esc_min_us', 'double', 1000.0, 500.0, 2500.0, 'us', 'Lowest commanded pulse width'),
    ('esc_max_us', 'double', 2000.0, 500.0, 2500.0, 'us', 'Highest commanded pulse width'),
    ('esc_stop_us', 'double', 1000.0, 500.0, 2500.0, 'us', 'Safe command (motors stopped)'),
    ('bumpless_tau_s', 'double', 0.3, 0.0, 100.0, 's',
     'Decay time of the output offset that makes a variant switch bumpless'),
    ('nl_linear_zone', 'double', 1e-3, 0.0, 1.0, '',
     'Half-width of the linear zone of |x|^beta near 0 when beta < 1 (Eq. 23)'),
    ('watchdog_s', 'double', 0.1, 0.005, 10.0, 's',
     'Steady-clock time without /attitude before the stop command'),
    ('lambda_mode', 'string', 'fuzzy', 0, 0, '',
     'Sliding-surface slope of the adaptive variants: fuzzy (adapted from |e|, [I-8]) or fixed '
     '(lambda_s)'),
]

# Per-axis parameters: default is a scalar or a dict axis -> value.
_AXIS = [
    ('kp', 'double', {'roll': 1.7, 'pitch': 5.8, 'yaw': 1.8}, 0.0, _INF, '1/rad',
     'Input scaling K_p of e (initial K_p(t) in the adaptive variants)', True),
    ('kd', 'double', {'roll': 2.1, 'pitch': 2.9, 'yaw': 2.4}, 0.0, _INF, 's/rad',
     'Input scaling K_d of edot (initial K_d(t) in the adaptive variants)', True),
    ('k1', 'double', {'roll': 3.4, 'pitch': 8.1, 'yaw': 12.7}, 0.0, _INF, 'N m',
     'FOPID proportional gain K1 [I-5]', True),
    ('k2', 'double', {'roll': 0.51, 'pitch': 1.12, 'yaw': 0.08}, 0.0, _INF, 'N m/s^lam',
     'FOPID integral gain K2 [I-5]', True),
    ('k3', 'double', {'roll': 1.3, 'pitch': 1.9, 'yaw': 0.7}, 0.0, _INF, 'N m s^mu',
     'FOPID derivative gain K3 [I-5]', True),
    ('mu', 'double', {'roll': 1.2, 'pitch': 1.1, 'yaw': 1.9}, 1e-6, 2.0 - 1e-6, '',
     'Fractional derivative order mu, in (0, 2)'),
    ('lam', 'double', {'roll': 0.8, 'pitch': 0.9, 'yaw': 0.7}, 1e-6, 2.0 - 1e-6, '',
     'Fractional integral order lambda, in (0, 2)'),
]
for _i, (_k1, _k2, _al, _be) in enumerate([(2.9, 0.04, 2.7, 5.8), (0.4, 0.01, 0.1, 0.2),
                                          (1.4, 0.03, 0.8, 1.2)], start=1):
    _role = {1: 'proportional', 2: 'integral', 3: 'derivative'}[_i]
    _AXIS += [
        (f'k{_i}1', 'double', _k1, 0.0, _INF, 'N m',
         f'Nonlinear FOPID {_role} base gain K_{_i}1 (Eq. 23)', True),
        (f'k{_i}2', 'double', _k2, 0.0, _INF, 'N m',
         f'Nonlinear FOPID {_role} extra gain K_{_i}2 near zero (Eq. 23)', True),
        (f'alpha{_i}', 'double', _al, 0.0, _INF, '',
         f'Nonlinear FOPID {_role} logistic steepness alpha_{_i} (Eq. 23)', True),
        (f'beta{_i}', 'double', _be, 1e-3, 20.0, '',
         f'Nonlinear FOPID {_role} power beta_{_i} (Eq. 23)', True),
    ]
_AXIS += [
    ('gamma_p', 'double', {'roll': 17.2, 'pitch': 25.1, 'yaw': 13.8}, 0.0, _INF, '',
     'Adaptation rate gamma_P of K_p (Eq. 21)', True),
    ('gamma_d', 'double', {'roll': 0.1, 'pitch': 0.7, 'yaw': 6.0}, 0.0, _INF, '',
     'Adaptation rate gamma_D of K_d (Eq. 22)', True),
    ('lambda_s', 'double', {'roll': 8.0, 'pitch': 6.0, 'yaw': 4.0}, 0.0, _INF, '1/s',
     'Sliding surface slope lambda of S = edot + lambda e (Eq. 20)', True),
    ('adapt_sign', 'double', 1.0, -1.0, 1.0, '',
     'Sign of the adaptation law: +1 descends 1/2 S^2 [I-6], -1 as printed in Eqs. (21)-(22)'),
    ('kp_min', 'double', 0.0, 0.0, _INF, '1/rad', 'Projection lower bound of K_p(t)', True),
    ('kp_max', 'double', 50.0, 0.0, _INF, '1/rad', 'Projection upper bound of K_p(t)', True),
    ('kd_min', 'double', 0.0, 0.0, _INF, 's/rad', 'Projection lower bound of K_d(t)', True),
    ('kd_max', 'double', 50.0, 0.0, _INF, 's/rad', 'Projection upper bound of K_d(t)', True),
    ('consequent_halfwidth', 'double', 0.05, 0.0, 0.5, '',
     'Half-width of the interval consequents around -1, -2/3 .. 1 [I-4]', True),
    ('torque_limit', 'double', {'roll': 0.5, 'pitch': 0.5, 'yaw': 0.2}, 0.0, 100.0, 'N m',
     'Saturation of the axis torque command', True),
    ('d_filter_hz', 'double', 10.0, 0.0, 1000.0, 'Hz',
     'Cut-off of the low-pass on D^mu (0 disables)', True),
    ('setpoint_rate_max', 'double', 3.0, 0.0, 1000.0, 'rad/s',
     'Setpoint slopes up to this are fed forward into edot; larger jumps count as steps', True),
    ('pid_kp', 'double', {'roll': 0.8, 'pitch': 0.8, 'yaw': 0.8}, 0.0, _INF, 'N m/rad',
     'PID proportional gain', True),
    ('pid_ki', 'double', {'roll': 0.3, 'pitch': 0.3, 'yaw': 0.3}, 0.0, _INF, 'N m/(rad s)',
     'PID integral gain', True),
    ('pid_kd', 'double', {'roll': 0.12, 'pitch': 0.12, 'yaw': 0.15}, 0.0, _INF, 'N m s/rad',
     'PID derivative gain (on the measured rate)', True),
    ('pid_d_filter_hz', 'double', 20.0, 0.0, 1000.0, 'Hz',
     'Cut-off of the low-pass on the PID rate term (0 disables)', True),
    ('pid_i_limit', 'double', 0.2, 0.0, _INF, 'N m', 'Clamp of the PID integral term', True),
]
_AXIS += [
    ('sigma_p', 'double', 0.1, 0.0, 100.0, '1/s',
     'Leakage of K_p(t) towards its initial value kp (sigma-modification [I-7]; 0 = Eq. 21 as '
     'printed)', True),
    ('sigma_d', 'double', 0.1, 0.0, 100.0, '1/s',
     'Leakage of K_d(t) towards its initial value kd (sigma-modification [I-7])', True),
    ('adapt_deadzone', 'double', 0.0, 0.0, 100.0, 'rad/s',
     'Dead zone on |S|: no gradient adaptation while |S| is below it (0 = off) [I-7]', True),
    ('lambda_small', 'double', {'roll': 12.0, 'pitch': 9.0, 'yaw': 6.0}, 0.5, 20.0, '1/s',
     'Fuzzy sliding-surface slope for |e| near 0 (singleton consequent) [I-8]', True),
    ('lambda_medium', 'double', {'roll': 8.0, 'pitch': 6.0, 'yaw': 4.0}, 0.5, 20.0, '1/s',
     'Fuzzy sliding-surface slope for |e| near 7.5 deg [I-8]', True),
    ('lambda_large', 'double', {'roll': 4.0, 'pitch': 3.0, 'yaw': 2.0}, 0.5, 20.0, '1/s',
     'Fuzzy sliding-surface slope for |e| near 15 deg and beyond [I-8]', True),
    ('lambda_tau_s', 'double', 0.2, 0.0, 100.0, 's',
     'Time constant of the low-pass on the fuzzy slope lambda(t) (0 = none) [I-8]', True),
]
for _v, _c, _s in (('v1', _CENTERS_V1, _SIGMA_V1), ('v2', _CENTERS_V2, _SIGMA_V2)):
    _AXIS += [
        (f'mf_{_v}_centers', 'double_array', _c, -1.5, 1.5, '',
         f'Centres of the 7 IT2 Gaussian sets of {_v}, NL..PL [I-2]'),
        (f'mf_{_v}_sigma_upper', 'double_array', _s, 1e-3, 2.0, '',
         f'Upper-MF widths of the 7 sets of {_v} [I-3]', True),
        (f'mf_{_v}_sigma_lower', 'double_array', [x / 2 for x in _s], 1e-3, 2.0, '',
         f'Lower-MF widths of the 7 sets of {_v}, <= sigma_upper [I-3]', True),
    ]


def _build():
    specs = [ParamSpec(*row) for row in _GLOBAL]
    for axis in AXES:
        for row in _AXIS:
            name, kind, default, lo, hi, unit, desc = row[:7]
            positive = row[7] if len(row) > 7 else False
            if isinstance(default, dict):
                default = default[axis]
            specs.append(ParamSpec(f'{axis}.{name}', kind, default, lo, hi, unit,
                                   f'{axis.capitalize()}: {desc}', positive))
    return {s.name: s for s in specs}


SPECS = _build()
AXIS_FIELDS = tuple(row[0] for row in _AXIS)


def defaults():
    """Return a fresh dict name -> default value of every parameter."""
    return {name: (list(s.default) if s.kind == 'double_array' else s.default)
            for name, s in SPECS.items()}


def check(name, value):
    """Return None if `value` is acceptable for parameter `name`, else a one-sentence reason."""
    spec = SPECS.get(name)
    if spec is None:
        return f'Unknown parameter {name!r}; see params.py for the list.'
    if spec.kind == 'string':
        if name == 'variant' and value not in VARIANTS:
            return f'Unknown variant {value!r}; choose one of {", ".join(VARIANTS)}.'
        if name == 'lambda_mode' and value not in LAMBDA_MODES:
            return f'Unknown lambda_mode {value!r}; choose one of {", ".join(LAMBDA_MODES)}.'
        return None
    values = list(value) if spec.kind == 'double_array' else [value]
    if spec.kind == 'double_array' and len(values) != N_SETS:
        return f'{name} needs {N_SETS} values, got {len(values)}.'
    for v in values:
        try:
            v = float(v)
        except (TypeError, ValueError):
            return f'{name} must be a number, got {v!r}.'
        if not math.isfinite(v):
            return f'{name} must be finite, got {v}.'
        if spec.positive and v < 0:
            return f'{name} must not be negative, got {v:g}.'
        if name.endswith(('.mu', '.lam')) and not 0.0 < v < 2.0:
            return f'{name} is a fractional order and must lie in (0, 2), got {v:g}.'
        if not spec.lo <= v <= spec.hi:
            return f'{name} must lie in [{spec.lo:g}, {spec.hi:g}] {spec.unit}, got {v:g}.'
    return None


def check_all(values):
    """Return None if a full parameter dict is consistent, else a one-sentence reason."""
    for name, value in values.items():
        reason = check(name, value)
        if reason:
            return reason
    for axis in AXES:
        for v in ('v1', 'v2'):
            up = values[f'{axis}.mf_{v}_sigma_upper']
            low = values[f'{axis}.mf_{v}_sigma_lower']
            if any(lw > u for lw, u in zip(low, up)):
                return (f'{axis}.mf_{v}_sigma_lower must not exceed {axis}.mf_{v}_sigma_upper '
                        '(the lower MF lies under the upper one, [I-3]).')
        if values[f'{axis}.kp_min'] > values[f'{axis}.kp_max']:
            return f'{axis}.kp_min must not exceed {axis}.kp_max.'
        if values[f'{axis}.kd_min'] > values[f'{axis}.kd_max']:
            return f'{axis}.kd_min must not exceed {axis}.kd_max.'
    if values['esc_min_us'] > values['esc_max_us']:
        return 'esc_min_us must not exceed esc_max_us.'
    if values['esc_duty1_us'] <= values['esc_duty0_us']:
        return 'esc_duty1_us must be larger than esc_duty0_us.'
    return None


def complete(params):
    """Return the defaults updated with `params` (unknown names raise ValueError)."""
    values = defaults()
    for name, value in (params or {}).items():
        if name not in SPECS:
            raise ValueError(f'Unknown parameter {name!r}; see params.py for the list.')
        values[name] = list(value) if SPECS[name].kind == 'double_array' else value
    return values
