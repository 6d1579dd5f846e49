"""
Design vectors per variant (Eq. (39), DESIGN §7) and their bounds from config/tuning/*.yaml.

A design vector Ξ holds, for every axis, the tunable gains of the variant (Eq. (39) for the
FOPID variants: K_p, K_d, K_1, K_2, K_3, μ, λ; Eq. (23)'s K_i1, K_i2, α_i, β_i for the
nonlinear ones; γ_P, γ_D of Eqs. (20)-(22), the leakages σ_P, σ_D [I-7], the three fuzzy slopes
λ_small, λ_medium, λ_large [I-8] and the initial K_p, K_d for the adaptive ones;
three gains for the PID baseline) followed by the MF parameters of the IT2 fuzzy system: per
input v1, v2 the centres NM..PM within Table 3's c rows (NL, PL pinned at -1, +1) and the seven
upper widths σ_upper within [0.1, 0.2]; σ_lower = ratio · σ_upper ([I-3], ratio 0.5).
By default one MF set serves the three axes, as Table 4 lists one per controller
(``mf.shared_axes: false`` tunes one set per axis).

The bounds file (YAML) of a variant::

    variant: it2_fopid
    gains:                 # per-axis field -> [low, high], or {roll: [..], pitch: .., yaw: ..}
      kp: [0.5, 10.0]      # a single number pins the field (it is set, not tuned)
    mf: {shared_axes: true, centers_low: [7], centers_high: [7], sigma_upper: [0.1, 0.2],
         sigma_lower_ratio: 0.5}
    fixed: {}              # any other controller parameter, set on every candidate

`DesignSpace.to_params(x)` returns the controller parameter dict (the names of
quad_attitude_control.params) of one vector; `from_params` is its inverse.
"""
from dataclasses import dataclass, field
import math
from pathlib import Path

import numpy as np
import yaml
from quad_attitude_control import params as cparams

AXES = cparams.AXES
FUZZY_VARIANTS = ('it2_fopid', 'it2_nl_fopid', 'adaptive_it2_fopid', 'adaptive_it2_nl_fopid')
VARIANTS = FUZZY_VARIANTS + ('pid',)
SET_NAMES = ('NL', 'NM', 'NS', 'Z', 'PS', 'PM', 'PL')
INPUTS = ('v1', 'v2')

_FOPID = ('k1', 'k2', 'k3', 'mu', 'lam')
_NL = tuple(f for i in (1, 2, 3) for f in (f'k{i}1', f'k{i}2', f'alpha{i}', f'beta{i}'))
_ADAPT = ('gamma_p', 'gamma_d', 'sigma_p', 'sigma_d', 'lambda_small', 'lambda_medium',
          'lambda_large')

# Per-axis fields of the design vector of each variant (the order of Ξ within an axis).
GAIN_FIELDS = {
    'it2_fopid': ('kp', 'kd') + _FOPID,
    'it2_nl_fopid': ('kp', 'kd') + _NL + ('mu', 'lam'),
    'adaptive_it2_fopid': _ADAPT + ('kp', 'kd') + _FOPID,
    'adaptive_it2_nl_fopid': _ADAPT + ('kp', 'kd') + _NL + ('mu', 'lam'),
    'pid': ('pid_kp', 'pid_ki', 'pid_kd'),
}

# Table 3 of the paper: bounds of the centres (NL and PL pinned) and of the widths.
TABLE3_CENTERS_LOW = (-1.0, -0.95, -0.5, -0.1, 0.1, 0.5, 1.0)
TABLE3_CENTERS_HIGH = (-1.0, -0.5, -0.1, 0.1, 0.5, 0.95, 1.0)
TABLE3_SIGMA = (0.1, 0.2)


@dataclass
class DesignSpace:
    """The design vector of one variant: labels, bounds and the map to controller parameters."""

    variant: str
    labels: list
    lower: np.ndarray
    upper: np.ndarray
    fixed: dict = field(default_factory=dict)
    pinned: dict = field(default_factory=dict)
    mf_shared: bool = True
    sigma_lower_ratio: float = 0.5
    source: str = ''

    @property
    def dim(self):
        """Return the number of entries of the design vector."""
        return len(self.labels)

    @property
    def has_mf(self):
        """Return True if the variant has the IT2 fuzzy system (all but the PID baseline)."""
        return self.variant != 'pid'

    def index(self):
        """Return {label: position in the vector}."""
        return {label: i for i, label in enumerate(self.labels)}

    def to_params(self, x):
        """Return the controller parameter dict of design vector x (with `variant`, `fixed`)."""
        x = np.asarray(x, dtype=float).ravel()
        if x.size != self.dim:
            raise ValueError(f'A {self.variant} design vector has {self.dim} entries, '
                             f'got {x.size}.')
        out = {'variant': self.variant}
        out.update(self.fixed)
        mf = {}
        for label, value in list(self.pinned.items()) + list(zip(self.labels, x)):
            if label.startswith('mf.'):
                mf[label] = float(value)
            else:
                out[label] = float(value)
        if self.has_mf:
            for axis in AXES:
                for inp in INPUTS:
                    scope = 'all' if self.mf_shared else axis
                    centers = [mf[f'mf.{scope}.{inp}.c_{s}'] for s in SET_NAMES]
                    upper = [mf[f'mf.{scope}.{inp}.sigma_{s}'] for s in SET_NAMES]
                    out[f'{axis}.mf_{inp}_centers'] = centers
                    out[f'{axis}.mf_{inp}_sigma_upper'] = upper
                    out[f'{axis}.mf_{inp}_sigma_lower'] = [
                        self.sigma_lower_ratio * s for s in upper]
        return out

    def from_params(self, values):
        """Return the design vector of a controller parameter dict (missing: defaults)."""
        full = cparams.complete({k: v for k, v in values.items() if k in cparams.SPECS})
        x = np.empty(self.dim)
        for i, label in enumerate(self.labels):
            if label.startswith('mf.'):
                _, scope, inp, what = label.split('.')
                axis = 'roll' if scope == 'all' else scope
                kind, name = what.split('_', 1) if what.startswith('c_') else ('sigma', what[6:])
                key = 'centers' if kind == 'c' else 'sigma_upper'
                x[i] = full[f'{axis}.mf_{inp}_{key}'][SET_NAMES.index(name)]
            else:
                x[i] = float(full[label])
        return x

    def clip(self, x):
        """Return x clipped to the bounds."""
        return np.clip(np.asarray(x, dtype=float), self.lower, self.upper)


def _pair(value, where):
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value), float(value)
    if (isinstance(value, (list, tuple)) and len(value) == 2
            and all(isinstance(v, (int, float)) for v in value)):
        low, high = float(value[0]), float(value[1])
        if low > high:
            raise ValueError(f'{where}: the lower bound {low:g} exceeds the upper {high:g}.')
        return low, high
    raise ValueError(f'{where} must be a number or a [low, high] pair, got {value!r}.')


def _gain_bounds(variant, gains, where):
    labels, low, high = [], [], []
    unknown = sorted(set(gains) - set(GAIN_FIELDS[variant]))
    if unknown:
        raise ValueError(f'{where}: {unknown[0]!r} is not a tuned field of {variant}; '
                         f'use one of {", ".join(GAIN_FIELDS[variant])}.')
    for name in GAIN_FIELDS[variant]:
        if name not in gains:
            raise ValueError(f'{where}: the bounds of {name!r} are missing.')
        spec = gains[name]
        for axis in AXES:
            value = spec[axis] if isinstance(spec, dict) else spec
            lo, hi = _pair(value, f'{where}: gains.{name}')
            pname = f'{axis}.{name}'
            for bound in (lo, hi):
                reason = cparams.check(pname, bound)
                if reason:
                    raise ValueError(f'{where}: {reason}')
            labels.append(pname)
            low.append(lo)
            high.append(hi)
    return labels, low, high


def _mf_bounds(mf, where):
    c_low = [float(v) for v in mf.get('centers_low', TABLE3_CENTERS_LOW)]
    c_high = [float(v) for v in mf.get('centers_high', TABLE3_CENTERS_HIGH)]
    s_low, s_high = _pair(mf.get('sigma_upper', list(TABLE3_SIGMA)), f'{where}: mf.sigma_upper')
    if len(c_low) != 7 or len(c_high) != 7:
        raise ValueError(f'{where}: mf.centers_low and mf.centers_high need 7 values (NL..PL).')
    if any(lo > hi for lo, hi in zip(c_low, c_high)):
        raise ValueError(f'{where}: a centre lower bound exceeds its upper bound.')
    if s_low <= 0.0:
        raise ValueError(f'{where}: the MF widths must be positive.')
    shared = bool(mf.get('shared_axes', True))
    labels, low, high = [], [], []
    for scope in (('all',) if shared else AXES):
        for inp in INPUTS:
            for s, lo, hi in zip(SET_NAMES, c_low, c_high):
                labels.append(f'mf.{scope}.{inp}.c_{s}')
                low.append(lo)
                high.append(hi)
            for s in SET_NAMES:
                labels.append(f'mf.{scope}.{inp}.sigma_{s}')
                low.append(s_low)
                high.append(s_high)
    ratio = float(mf.get('sigma_lower_ratio', 0.5))
    if not 0.0 < ratio <= 1.0:
        raise ValueError(f'{where}: mf.sigma_lower_ratio must lie in (0, 1].')
    return labels, low, high, shared, ratio


def space_from_dict(data, where='bounds'):
    """Return the DesignSpace of a parsed bounds file (see the module docstring)."""
    if not isinstance(data, dict):
        raise ValueError(f'{where} must be a mapping with variant, gains and mf.')
    variant = data.get('variant')
    if variant not in VARIANTS:
        raise ValueError(f'{where}: unknown variant {variant!r}; use one of '
                         f'{", ".join(VARIANTS)}.')
    labels, low, high = _gain_bounds(variant, data.get('gains') or {}, where)
    shared, ratio = True, 0.5
    if variant != 'pid':
        m_labels, m_low, m_high, shared, ratio = _mf_bounds(data.get('mf') or {}, where)
        labels += m_labels
        low += m_low
        high += m_high
    fixed = dict(data.get('fixed') or {})
    for name, value in fixed.items():
        reason = cparams.check(name, value)
        if reason:
            raise ValueError(f'{where}: fixed: {reason}')
    # a field whose bounds coincide is pinned: set on every candidate, not searched
    pinned = {n: lo for n, lo, hi in zip(labels, low, high) if lo == hi}
    free = [i for i, n in enumerate(labels) if n not in pinned]
    return DesignSpace(variant, [labels[i] for i in free], np.array([low[i] for i in free]),
                       np.array([high[i] for i in free]), fixed, pinned, shared, ratio, where)


def bounds_path(variant, config=None):
    """Return config/tuning/<variant>.yaml."""
    if config is None:
        from quad_attitude_control.paths import config_dir
        config = config_dir()
    return Path(config) / 'tuning' / f'{variant}.yaml'


def load_space(variant=None, path=None):
    """Load the DesignSpace of `variant` from `path` (default config/tuning/<variant>.yaml)."""
    path = Path(path) if path else bounds_path(variant)
    if not path.exists():
        raise ValueError(f'The bounds file {path} does not exist; create it or pass another.')
    with open(path) as f:
        data = yaml.safe_load(f)
    space = space_from_dict(data, str(path))
    if variant is not None and space.variant != variant:
        raise ValueError(f'{path} holds the bounds of {space.variant}, not {variant}.')
    return space


# Which smaller variants each fuzzy variant contains (flies exactly, nested_params).
CONTAINS = {'it2_fopid': (),
            'it2_nl_fopid': ('it2_fopid',),
            'adaptive_it2_fopid': ('it2_fopid',),
            'adaptive_it2_nl_fopid': ('it2_fopid', 'it2_nl_fopid', 'adaptive_it2_fopid')}


# The input scaling of the PID-equivalent it2_fopid point [1/rad]: sat(K_p e) stays linear up to
# |e| = 1/K_p = 0.5 rad (29 deg), beyond the largest step of the training suite.
PID_EQUIVALENT_INPUT_SCALE = 2.0


def pid_equivalent(params, input_scale=PID_EQUIVALENT_INPUT_SCALE):
    """
    Return it2_fopid parameters that fly close to the PID baseline's `params` (not exactly).

    For small signals the IT2 system with the default MFs (centres -1 .. 1 spaced 1/3, the
    diagonal rule base [I-1], consequents spaced 1/3 [I-4]) is close to the sum of its inputs,
    w ~ v1 + v2 = K_p e + K_d edot, and with mu = lam = 1 the FOPID on it is
    K1 w + K2 int(w) + K3 dw/dt. Matching P, I and D of the PID with K3 = 0:
    K2 K_p = Ki, K1 K_d = Kd and K1 K_p + K2 K_d = Kp, so K1 is the larger root of
    K_p K1^2 - Kp K1 + K2 Kd = 0. The match is approximate: the fuzzy surface bends before the
    inputs saturate, its derivative input carries the setpoint's derivative (the PID's is on
    the measured rate), and the FOPID's anti-windup acts on w, not on the PID's integral.
    It is the start the robust protocol gives it2_fopid's search (tune.run), so that the fuzzy
    search starts no worse than the baseline it is compared with (DESIGN §7).
    """
    out = {'variant': 'it2_fopid'}
    for axis in AXES:
        kp, ki, kd = (float(params.get(f'{axis}.pid_{k}', 0.0)) for k in ('kp', 'ki', 'kd'))
        k2 = ki / input_scale
        root = math.sqrt(max(kp * kp - 4.0 * input_scale * k2 * kd, 0.0))
        k1 = (kp + root) / (2.0 * input_scale)
        out.update({f'{axis}.kp': input_scale, f'{axis}.kd': kd / k1 if k1 > 0.0 else 0.0,
                    f'{axis}.k1': k1, f'{axis}.k2': k2, f'{axis}.k3': 0.0,
                    f'{axis}.mu': 1.0, f'{axis}.lam': 1.0})
    return out


def nested_params(variant, params, source='it2_fopid'):
    """
    Return the controller parameters of `variant` that fly exactly as `source`'s `params`.

    Every fuzzy variant contains it2_fopid (DESIGN §7): the nonlinear FOPID with K_i2 = 0,
    alpha_i = 0, beta_i = 1 is K_i1 x (K_i1 = K_i), and the adaptive scaling with gamma = 0
    keeps K_p(t) = K_p, K_d(t) = K_d whatever the leakage or the slope lambda(t). So
    adaptive_it2_nl_fopid also contains it2_nl_fopid (gamma = 0) and adaptive_it2_fopid (the
    nonlinear FOPID reduced); CONTAINS lists the pairs.
    """
    if source != variant and source not in CONTAINS.get(variant, ()):
        raise ValueError(f'{variant} does not contain {source}.')
    out = {k: v for k, v in params.items() if k != 'variant'}
    out['variant'] = variant
    if 'nl' in variant.split('_') and 'nl' not in source.split('_'):
        for axis in AXES:
            for i in (1, 2, 3):
                out[f'{axis}.k{i}1'] = float(params.get(f'{axis}.k{i}', 0.0))
                out[f'{axis}.k{i}2'] = 0.0
                out[f'{axis}.alpha{i}'] = 0.0
                out[f'{axis}.beta{i}'] = 1.0
    if variant.startswith('adaptive') and not source.startswith('adaptive'):
        for axis in AXES:
            out[f'{axis}.gamma_p'] = 0.0
            out[f'{axis}.gamma_d'] = 0.0
    return out
