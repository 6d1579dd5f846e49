"""
Suites: the scenarios x stands a controller is tuned on (train) or accepted on (validation).

A suite is a YAML file in config/suites (DESIGN §7, "Tuned for a stand"):

    description: ...
    plants:                       # perturbations of the stand, relative to it
      nominal: {}
      slow_late: {inertia_scale: 1.3, motor_constant_scale: 0.85, battery_v: 14.8,
                  extra_delay_samples: 1, set: {stand.cg_height: 0.01}}
    members:
      - {scenario: steps, plant: slow_late}

A member is one scenario (config/scenarios) flown on one plant of the suite; a validation
member may add `stop_until_s` (the acceptance's stop check starts there: a gust beyond the
actuators pins the stand on its stop by design, and what is judged is the return) and, with it,
`windup_excess_deg` (the acceptance's windup check: the return's undershoot may exceed that of the
same gains without integral action by at most this much; quad_tuning.acceptance). The plant keys
scale the base stand's (config/plant_sim.yaml or an identified twin) inertias ixx, iyy, izz
(`inertia_scale`), motor constants K_tm and K_em together (`motor_constant_scale`: for a DC
motor in SI units they are one constant), set the battery voltage (`battery_v`), add samples
of loop delay to `sensor.delay_samples` (`extra_delay_samples`: the delay line of the
estimate, so the node path and the batch path fly the same delay) and set any other flat plant
parameter (`set`). `Suite.digest` hashes the suite file and every scenario file it names, so a
summary that names the suite and its digest names exactly what was flown. Pure: no rclpy.
"""
from dataclasses import dataclass
import hashlib
from pathlib import Path

import yaml

from quad_attitude_control.paths import config_dir, named_config
from quad_plant_sim.params import resolve
from quad_scenarios.scenario import load_scenario, scenario_path


class SuiteError(ValueError):
    """A suite file that cannot be used (the message names the file and the fix)."""


PLANT_KEYS = ('inertia_scale', 'motor_constant_scale', 'battery_v', 'extra_delay_samples',
              'set')
INERTIAS = ('model.ixx', 'model.iyy', 'model.izz')
MOTOR_CONSTANTS = ('model.motor_torque_constant', 'model.motor_back_emf_constant')


@dataclass
class Member:
    """One scenario flown on one plant of a suite."""

    scenario: object            # a loaded quad_tuning.scenario.Scenario
    plant_name: str
    plant: dict                 # the suite's plant keys (PLANT_KEYS)
    stop_until_s: float = 0.0   # acceptance: touching a stop before this time is by design
    windup_excess_deg: float = None   # acceptance: the return's undershoot beyond no-integral

    @property
    def label(self):
        """Return '<scenario>@<plant>' (the member's name in summaries)."""
        return f'{self.scenario.name}@{self.plant_name}'

    def plant_params(self, base):
        """Return flat plant parameters: `base` (the stand) with this member's perturbation."""
        return perturbed(base, self.plant)


@dataclass
class Suite:
    """A loaded suite: its name, file digest and members."""

    name: str
    path: Path
    digest: str
    description: str
    members: list

    def describe(self):
        """Return the JSON-able identity of the suite: name, file, digest and member labels."""
        return {'name': self.name, 'file': str(self.path), 'sha256': self.digest,
                'members': [m.label for m in self.members]}


def perturbed(base, plant):
    """Return a copy of the flat plant parameters `base` with the perturbation `plant` applied."""
    values = resolve(base or {})
    out = dict(base or {})
    if 'inertia_scale' in plant:
        for name in INERTIAS:
            out[name] = values[name] * float(plant['inertia_scale'])
    if 'motor_constant_scale' in plant:
        for name in MOTOR_CONSTANTS:
            out[name] = values[name] * float(plant['motor_constant_scale'])
    if 'battery_v' in plant:
        out['battery.voltage'] = float(plant['battery_v'])
    if 'extra_delay_samples' in plant:
        out['sensor.delay_samples'] = (int(values['sensor.delay_samples'])
                                       + int(plant['extra_delay_samples']))
    out.update(plant.get('set') or {})
    return out


def suite_path(name_or_path):
    """Return the file of a suite name (config/suites/<name>.yaml) or a path."""
    return named_config('suites', name_or_path)


def load_suite(name_or_path):
    """Load a suite by name or path; raise SuiteError (one sentence) for a bad file."""
    path = suite_path(name_or_path)
    if not path.is_file():
        available = sorted(q.stem for q in (config_dir() / 'suites').glob('*.yaml'))
        raise SuiteError(f"Suite '{name_or_path}' not found at {path}; use one of {available} "
                         'or a path to a YAML file.')
    text = path.read_text()
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise SuiteError(f'{path} is not valid YAML ({exc.__class__.__name__}); fix it.')
    if not isinstance(doc, dict) or set(doc) - {'description', 'plants', 'members'}:
        raise SuiteError(f'{path} must be a mapping of description, plants and members.')
    plants = doc.get('plants') or {}
    if not isinstance(plants, dict):
        raise SuiteError(f'{path}: plants must map a name to its perturbation.')
    for pname, plant in plants.items():
        _check_plant(path, pname, plant)
    rows = doc.get('members') or []
    if not isinstance(rows, list) or not rows:
        raise SuiteError(f'{path}: members must be a non-empty list of {{scenario, plant}}.')
    digest = hashlib.sha256(text.encode())
    members, seen = [], set()
    for row in rows:
        if (not isinstance(row, dict) or not {'scenario', 'plant'} <= set(row)
                or set(row) - {'scenario', 'plant', 'stop_until_s', 'windup_excess_deg'}):
            raise SuiteError(f'{path}: each member is {{scenario: NAME, plant: NAME}} '
                             '(optionally stop_until_s: SECONDS, windup_excess_deg: DEG), '
                             f'got {row!r}.')
        stop_until = _number(row.get('stop_until_s', 0.0))
        if not stop_until >= 0.0:
            raise SuiteError(f'{path}: stop_until_s must be a number of seconds >= 0, '
                             f'got {row!r}.')
        windup = row.get('windup_excess_deg')
        if windup is not None:
            windup = _number(windup)
            if not (windup >= 0.0 and stop_until > 0.0):
                raise SuiteError(f'{path}: windup_excess_deg must be a number of degrees >= 0 '
                                 f'on a member with stop_until_s > 0 (the release), got {row!r}.')
        if row['plant'] not in plants:
            raise SuiteError(f"{path}: member plant '{row['plant']}' is not in plants "
                             f'({", ".join(plants)}).')
        scenario = load_scenario(row['scenario'])
        if row['scenario'] not in seen:
            seen.add(row['scenario'])
            digest.update(scenario_path(row['scenario']).read_bytes())
        members.append(Member(scenario, row['plant'], plants[row['plant']], stop_until, windup))
    return Suite(path.stem, path, digest.hexdigest(), str(doc.get('description', '')), members)


def _number(value):
    """Return float(value), or nan where it is not a number (the caller's check refuses it)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return float('nan')


def _check_plant(path, pname, plant):
    if not isinstance(plant, dict) or set(plant) - set(PLANT_KEYS):
        raise SuiteError(f'{path}: plant {pname} must be a mapping of {", ".join(PLANT_KEYS)}.')
    try:
        resolve(perturbed({}, plant))
    except (TypeError, ValueError) as exc:
        raise SuiteError(f'{path}: plant {pname}: {exc}')
