"""
Scenarios: a duration, piecewise-constant setpoints per axis and plant options (DESIGN §6).

A scenario is a YAML file in config/scenarios (degrees in the file, radians in the API):

    duration_s: 30.0
    rate_hz: 50
    setpoints_deg: {roll: [[t_s, deg], ...], pitch: [...], yaw: [...]}
    period_s: 30.0         # optional: the setpoints repeat with this period (t mod period_s)
    plant: {noise: bool, initial_attitude_deg: [r, p, y], uncertainty: frac,
            disturbance: {step_time_s: .., step_torque_roll: .. (keys of disturbance.*)}}
    excitation: [{axis: roll, kind: prbs, start_s: 2, duration_s: 16, amplitude_deg: 12,
                  bit_s: 0.4, levels: 2, seed: 1}, ...]          (optional)
                 {axis: yaw, kind: sine, start_s: 2, duration_s: 8, amplitude_deg: 20,
                  period_s: 4}                                     (a tracking manoeuvre)

Each axis value holds from its breakpoint time to the next one. An `excitation` entry is a
seeded pseudo-random binary (levels: 2) or multi-level sequence on one axis: every `bit_s` a
new value is drawn from `levels` equally spaced values in [-amplitude, +amplitude]; it replaces
the axis's breakpoints inside [start_s, start_s + duration_s) and the axis returns to its own
profile after. A `sine` entry is amplitude · sin(2π (t − start_s) / period_s), one breakpoint
per sample (rate_hz): a tracking manoeuvre for the batch evaluator (it has far more than the
100 setpoint changes the graph is sent ahead of time). Both expand into ordinary breakpoints
(so the graph, the batch evaluator and the stand fly them alike); files without them are
unchanged. Pure: no rclpy.
"""
from dataclasses import dataclass, field
import math

import numpy as np
import yaml

from quad_attitude_control.interface import AXES
from quad_attitude_control.paths import config_dir, named_config
from quad_plant_sim.params import resolve


class ScenarioError(ValueError):
    """A scenario file that cannot be used (the message names the file and the fix)."""


@dataclass
class Scenario:
    """A loaded scenario; breakpoints in rad, times in s."""

    name: str
    duration_s: float
    rate_hz: float
    breakpoints: dict                      # axis -> (times[M] [s], values[M] [rad])
    plant: dict = field(default_factory=dict)   # flat config/plant_sim.yaml keys
    period_s: float = 0.0                  # > 0: the setpoints repeat every period_s

    @property
    def dt(self):
        """Return the sample period [s]."""
        return 1.0 / self.rate_hz

    @property
    def n_samples(self):
        """Return K, the number of control steps (duration × rate)."""
        return int(round(self.duration_s * self.rate_hz))

    def sample_times(self):
        """Return t_k = k / rate_hz [s] for k = 0..K−1, float64[K]."""
        return np.arange(self.n_samples) / self.rate_hz

    def setpoints(self, t):
        """Return r[K, 3] (roll, pitch, yaw) [rad] at times t[K] [s] (piecewise constant)."""
        t = np.asarray(t, dtype=np.float64)
        if self.period_s > 0.0:
            t = t - self.period_s * np.floor((t + 1e-9) / self.period_s)
        r = np.empty(t.shape + (3,))
        for j, axis in enumerate(AXES):
            times, values = self.breakpoints[axis]
            idx = np.searchsorted(times, t + 1e-9, side='right') - 1
            r[..., j] = values[np.clip(idx, 0, len(values) - 1)]
        return r

    def setpoint_changes(self):
        """Return [(t_s, r[3] rad)] at every time any axis changes, sorted, starting at t = 0."""
        times = {0.0} | {float(t) for a in AXES for t in self.breakpoints[a][0]}
        if self.period_s > 0.0:
            cycles = int(math.ceil(self.duration_s / self.period_s))
            times = {round(t + c * self.period_s, 9) for c in range(cycles) for t in times}
        times = [t for t in sorted(times) if t < self.duration_s]
        values = self.setpoints(np.array(times))
        return [(t, values[i]) for i, t in enumerate(times)]

    def plant_params(self, base=None):
        """Return `base` (flat plant parameters) updated with this scenario's plant options."""
        merged = dict(base or {})
        merged.update(self.plant)
        return merged


def scenario_path(name_or_path):
    """Return the file of a scenario name (config/scenarios/<name>.yaml) or a path."""
    return named_config('scenarios', name_or_path)


def load_scenario(name_or_path='pulse'):
    """Load a scenario by name or path; raise ScenarioError (one sentence) for a bad file."""
    path = scenario_path(name_or_path)
    if not path.is_file():
        available = sorted(q.stem for q in (config_dir() / 'scenarios').glob('*.yaml'))
        raise ScenarioError(f"Scenario '{name_or_path}' not found at {path}; "
                            f"use one of {available} or a path to a YAML file.")
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{path} is not valid YAML ({exc.__class__.__name__}); fix it.')
    if not isinstance(doc, dict):
        raise ScenarioError(f'{path} must be a mapping with duration_s, rate_hz, setpoints_deg.')
    return _parse(path.stem, path, doc)


def _number(doc, key, path, default=None, positive=True):
    value = doc.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f'{path}: {key} must be a finite number, got {value!r}.')
    if positive and value <= 0:
        raise ScenarioError(f'{path}: {key} must be positive, got {value}.')
    return float(value)


def _parse(name, path, doc):
    keys = ('duration_s', 'rate_hz', 'setpoints_deg', 'period_s', 'plant', 'description',
            'excitation')
    unknown = set(doc) - set(keys)
    if unknown:
        raise ScenarioError(f'{path}: unknown key(s) {sorted(unknown)}; '
                            f'allowed: {", ".join(keys)}.')
    duration = _number(doc, 'duration_s', path)
    period = _number(doc, 'period_s', path) if 'period_s' in doc else 0.0
    rate = _number(doc, 'rate_hz', path, default=50.0)
    sp = doc.get('setpoints_deg') or {}
    if not isinstance(sp, dict):
        raise ScenarioError(f'{path}: setpoints_deg must map roll/pitch/yaw to [[t_s, deg], ...].')
    breakpoints = {axis: _axis(sp.get(axis, [[0, 0]]), axis, path) for axis in AXES}
    extra = set(sp) - set(AXES)
    if extra:
        raise ScenarioError(f'{path}: setpoints_deg has unknown axes {sorted(extra)}.')
    excitation = doc.get('excitation') or []
    if not isinstance(excitation, list):
        raise ScenarioError(f'{path}: excitation must be a list of {{axis, kind: prbs, ...}}.')
    for entry in excitation:
        axis, times, values, end = _excitation(entry, path, rate)
        breakpoints[axis] = _overlay(breakpoints[axis], times, values, end)
    if period and any(times[-1] >= period for times, _ in breakpoints.values()):
        raise ScenarioError(f'{path}: every breakpoint must lie before period_s = {period:g} s.')
    return Scenario(name, duration, rate, breakpoints, _plant(doc.get('plant') or {}, path),
                    period)


def _axis(points, axis, path):
    try:
        arr = np.array(points, dtype=np.float64).reshape(-1, 2)
    except (TypeError, ValueError):
        raise ScenarioError(f'{path}: setpoints_deg.{axis} must be a list of [t_s, deg] pairs.')
    if len(arr) == 0 or not np.all(np.isfinite(arr)):
        raise ScenarioError(f'{path}: setpoints_deg.{axis} needs finite [t_s, deg] pairs.')
    if np.any(np.diff(arr[:, 0]) <= 0) or arr[0, 0] < 0:
        raise ScenarioError(f'{path}: setpoints_deg.{axis} times must start >= 0 and increase.')
    if axis != 'yaw' and np.any(np.abs(arr[:, 1]) > 35.0):
        raise ScenarioError(f'{path}: setpoints_deg.{axis} exceeds the stand limit of 35 deg.')
    return arr[:, 0].copy(), np.radians(arr[:, 1])


def _plant(plant, path):
    if not isinstance(plant, dict):
        raise ScenarioError(f'{path}: plant must be a mapping (noise, initial_attitude_deg, ...).')
    unknown = set(plant) - {'noise', 'initial_attitude_deg', 'uncertainty', 'disturbance'}
    if unknown:
        raise ScenarioError(f'{path}: plant has unknown key(s) {sorted(unknown)}; allowed: '
                            'noise, initial_attitude_deg, uncertainty, disturbance.')
    out = {}
    if 'noise' in plant:
        if not isinstance(plant['noise'], bool):
            raise ScenarioError(f'{path}: plant.noise must be true or false.')
        out['sensor.noise'] = plant['noise']
    if 'initial_attitude_deg' in plant:
        att = plant['initial_attitude_deg']
        if not (isinstance(att, list) and len(att) == 3):
            raise ScenarioError(f'{path}: plant.initial_attitude_deg must be [roll, pitch, yaw].')
        for axis, value in zip(AXES, att):
            out[f'initial.{axis}'] = math.radians(_number({'v': value}, 'v', path, positive=False))
    if 'uncertainty' in plant:
        out['uncertainty.relative'] = _number(plant, 'uncertainty', path, positive=False)
    for key, value in (plant.get('disturbance') or {}).items():
        out[f'disturbance.{key}'] = value
    try:
        resolve(out)
    except ValueError as exc:
        raise ScenarioError(f'{path}: {exc}')
    return out


EXCITATION_KEYS = ('axis', 'kind', 'start_s', 'duration_s', 'amplitude_deg', 'bit_s', 'levels',
                   'seed')
SINE_KEYS = ('axis', 'kind', 'start_s', 'duration_s', 'amplitude_deg', 'period_s')


def _excitation(entry, path, rate=50.0):
    """Return (axis, times [s], values [rad], end [s]) of one `excitation` entry."""
    if isinstance(entry, dict) and entry.get('kind') == 'sine':
        return _sine(entry, path, rate)
    if not isinstance(entry, dict) or entry.get('kind') != 'prbs':
        raise ScenarioError(f'{path}: each excitation entry needs kind: prbs or sine '
                            f'(got {entry!r}).')
    axis, start, duration, amplitude = _excitation_common(entry, path, EXCITATION_KEYS,
                                                          'excitation')
    bit = _number(entry, 'bit_s', path)
    levels = entry.get('levels', 2)
    seed = entry.get('seed', 0)
    if not isinstance(levels, int) or isinstance(levels, bool) or levels < 2:
        raise ScenarioError(f'{path}: excitation levels must be an integer >= 2, got {levels!r}.')
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ScenarioError(f'{path}: excitation seed must be an integer >= 0, got {seed!r}.')
    n_bits = max(1, int(math.ceil(duration / bit - 1e-9)))
    grid = np.linspace(-amplitude, amplitude, levels)
    draws = grid[np.random.default_rng(seed).integers(0, levels, n_bits)]
    times = start + bit * np.arange(n_bits)
    keep = np.r_[True, draws[1:] != draws[:-1]]      # a repeated value is no breakpoint
    return axis, times[keep], np.radians(draws[keep]), start + duration


def _excitation_common(entry, path, keys, what):
    """Return (axis, start [s], duration [s], amplitude [deg]) of an entry, checked."""
    unknown = set(entry) - set(keys)
    if unknown:
        raise ScenarioError(f'{path}: {what} has unknown key(s) {sorted(unknown)}; '
                            f'allowed: {", ".join(keys)}.')
    axis = entry.get('axis')
    if axis not in AXES:
        raise ScenarioError(f'{path}: excitation axis must be one of {AXES}, got {axis!r}.')
    start = _number(entry, 'start_s', path, positive=False)
    duration = _number(entry, 'duration_s', path)
    amplitude = _number(entry, 'amplitude_deg', path)
    if start < 0:
        raise ScenarioError(f'{path}: excitation start_s must be >= 0, got {start}.')
    if axis != 'yaw' and amplitude > 35.0:
        raise ScenarioError(f'{path}: excitation on {axis} exceeds the stand limit of 35 deg.')
    return axis, start, duration, amplitude


def _sine(entry, path, rate):
    """Return (axis, times, values, end) of a `kind: sine` entry: one breakpoint per sample."""
    axis, start, duration, amplitude = _excitation_common(entry, path, SINE_KEYS,
                                                          'sine excitation')
    period = _number(entry, 'period_s', path)
    times = start + np.arange(int(round(duration * rate))) / rate
    values = amplitude * np.sin(2.0 * math.pi * (times - start) / period)
    return axis, times, np.radians(values), start + duration


def _overlay(base, times, values, end):
    """Return `base` breakpoints with (times, values) in force on [times[0], end)."""
    bt, bv = base
    before, later = bt < times[0], bt >= end - 1e-9
    in_force = bv[max(np.searchsorted(bt, end + 1e-9, side='right') - 1, 0)]
    t_end, v_end = ([], []) if np.any(np.abs(bt - end) <= 1e-9) else ([end], [in_force])
    return (np.r_[bt[before], times, t_end, bt[later]],
            np.r_[bv[before], values, v_end, bv[later]])
