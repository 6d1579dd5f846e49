"""
Checks of what a user types on a command line, made before anything flies.

Every check raises InputError with one sentence that names the input and the fix; a command
line tool prints it (`report`) and exits 2, never with a traceback. The demo, compare, tune,
robustness, sim_graph and identify check all their inputs this way before the first flight.
"""
import re
import sys
from pathlib import Path

import yaml

from quad_attitude_control.params import VARIANTS

# A ROS namespace: tokens of letters, digits and '_', not starting with a digit (REP 144).
_NS_TOKEN = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')


class InputError(ValueError):
    """An input a user gave that cannot be used (the message names it and the fix)."""


def report(prog, exc, out=None):
    """Print `prog: <one sentence>` to stderr; return the exit status 2."""
    print(f'{prog}: {exc}', file=out or sys.stderr)
    return 2


def variants(text, option='--variants', allowed=VARIANTS, minimum=1):
    """Return the variants of a comma list, in order, or raise naming the unknown ones."""
    names = [v.strip() for v in str(text).split(',') if v.strip()]
    unknown = [v for v in names if v not in allowed]
    if unknown:
        raise InputError(f'{option}: unknown variant(s) {", ".join(unknown)}; use a comma list '
                         f'of {", ".join(allowed)}.')
    if len(names) < minimum:
        raise InputError(f'{option} needs at least {minimum} of {", ".join(allowed)}.')
    return names


def existing_file(path, option):
    """Return `path` as a Path if it is a file, else raise naming the option."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f'{option}: {path} does not exist (or is not a file); pass an '
                         'existing file.')
    return p


def parameter_file(path, node, option):
    """
    Return a ROS parameter file with a `<node>: ros__parameters:` section, or raise.

    Keys `/<node>` and `/**` count too, as for the nodes themselves.
    """
    p = existing_file(path, option)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise InputError(f'{option}: {path} is not valid YAML ({exc.__class__.__name__}); '
                         'fix it.') from None
    for key in (node, '/' + node, '/**'):
        section = doc.get(key) if isinstance(doc, dict) else None
        if isinstance(section, dict) and isinstance(section.get('ros__parameters'), dict):
            return p
    raise InputError(f'{option}: {path} has no `{node}: ros__parameters:` section; pass a ROS '
                     f'parameter file for {node}.')


def plant_file(path, option='--plant-params'):
    """Return a plant_sim parameter file (`plant_sim: ros__parameters:`), or raise."""
    return parameter_file(path, 'plant_sim', option)


def gains_file(path, option='--params-file'):
    """Return a controller parameter file (`attitude_controller: ros__parameters:`), or raise."""
    return parameter_file(path, 'attitude_controller', option)


def namespace(text, option='--namespace'):
    """Return a ROS namespace without its slashes ('' for the root), or raise."""
    ns = str(text).strip('/')
    if ns and not all(_NS_TOKEN.match(tok) for tok in ns.split('/')):
        raise InputError(f'{option}: {text!r} is not a ROS namespace; use letters, digits and '
                         "'_' separated by '/', not starting with a digit (e.g. stand2).")
    return ns


def scenario_file(name_or_path, scenarios_dir, option='--scenario'):
    """
    Return the file of a scenario name (<scenarios_dir>/<name>.yaml) or path, or raise.

    Only that the file exists: quad_scenarios.scenario.load_scenario checks its content (for
    the packages above this one; sim_graph cannot import it and lets setpoint_player do so).
    """
    p = Path(name_or_path)
    if p.suffix not in ('.yaml', '.yml') and not p.exists():
        p = Path(scenarios_dir) / f'{name_or_path}.yaml'
    if not p.is_file():
        names = sorted(q.stem for q in Path(scenarios_dir).glob('*.yaml'))
        raise InputError(f"{option}: scenario {name_or_path!r} not found ({p}); use one of "
                         f'{", ".join(names)} or a path to a YAML file.')
    return p
