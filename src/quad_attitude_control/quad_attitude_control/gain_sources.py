"""
Where each variant's gains come from: a search path of folders holding `<variant>.yaml`.

    path, gains = load('it2_fopid', 'tuned:controller')   # config/tuned/it2_fopid.yaml first

The controller node loads the first file found when `variant` changes (and at start), so a
switch flies the new variant with its own gains; the demo and sim_graph name the same files.
The default search path is config/tuned (the committed GWO results) and then config/controller
(the paper's Table 4 presets). A file is a ROS parameter file (`attitude_controller:
ros__parameters:`); the parameters it names are set, the others keep their values (limits and
stand constants a user set stay). Pure Python: no rclpy here.
"""
from pathlib import Path

import yaml

from . import params as prm
from .paths import config_dir

NODE_NAME = 'attitude_controller'
DEFAULT_SEARCH_PATH = 'tuned:controller'
SEARCH_PATH_SPEC = prm.ParamSpec(
    'gains_search_path', 'string', DEFAULT_SEARCH_PATH, 0, 0, '',
    'Folders searched in order for <variant>.yaml when variant changes (and at start), '
    "separated by ':'; relative ones are inside the config folder (tuned = config/tuned, "
    'controller = config/controller presets); the parameters the first file found names are '
    'loaded, a variant with no file is refused; empty: a switch keeps the current values')
GAINS_FILE_SPEC = prm.ParamSpec(
    'gains_file', 'string', '', 0, 0, '',
    "Set by the node: the file the current variant's gains were loaded from (empty: none, "
    'the values were given at start or gains_search_path is empty); a per-gain set afterwards '
    'still wins')
SPECS = {s.name: s for s in (SEARCH_PATH_SPEC, GAINS_FILE_SPEC)}


class GainsError(ValueError):
    """A variant's gains cannot be loaded; the message is one sentence naming the fix."""


def search_dirs(search_path):
    """Return the folders of a ':'-separated search path (relative: inside config/)."""
    dirs = []
    for part in (search_path or '').split(':'):
        part = part.strip()
        if not part:
            continue
        p = Path(part).expanduser()
        dirs.append(p if p.is_absolute() else config_dir() / p)
    return dirs


def find(variant, search_path):
    """Return the first `<variant>.yaml` on the search path, or None."""
    for folder in search_dirs(search_path):
        candidate = folder / f'{variant}.yaml'
        if candidate.is_file():
            return candidate
    return None


def _flatten(tree, prefix=''):
    out = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(_flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def read_file(path):
    """Return the flat attitude_controller parameters of a ROS parameter file."""
    try:
        doc = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise GainsError(f'{path} cannot be read as YAML ({exc}); fix or remove it.') from exc
    for key in (NODE_NAME, '/' + NODE_NAME, '/**'):
        section = doc.get(key) if isinstance(doc, dict) else None
        if isinstance(section, dict) and isinstance(section.get('ros__parameters'), dict):
            return _flatten(section['ros__parameters'])
    raise GainsError(f'{path} has no `{NODE_NAME}: ros__parameters:` section; '
                     'write it as a ROS parameter file.')


def load(variant, search_path):
    """
    Return (path, {name: value}) of `variant`'s gains: the first file on the search path.

    Raises GainsError (one sentence) when no file exists, the file names another variant, or a
    value is not acceptable (params.check). `variant` itself is not in the returned dict.
    """
    dirs = search_dirs(search_path)
    path = find(variant, search_path)
    if path is None:
        where = ', '.join(str(d / f'{variant}.yaml') for d in dirs) or 'nowhere (empty path)'
        raise GainsError(
            f'No gains for variant {variant!r}: looked for {where}; tune it '
            f'(python -m quad_tuning.tune --variant {variant}), add a preset, or point '
            'gains_search_path at a folder that has one.')
    gains = read_file(path)
    named = gains.pop('variant', variant)
    if named != variant:
        raise GainsError(f'{path} is for variant {named!r}, not {variant!r}; '
                         'fix its variant line or its name.')
    for name, value in gains.items():
        reason = prm.check(name, list(value) if isinstance(value, (list, tuple)) else value)
        if reason:
            raise GainsError(f'{path}: {reason}')
    return path, gains


def display(path):
    """Return `path` relative to the project folder when it lies inside it."""
    try:
        return str(Path(path).resolve().relative_to(config_dir().resolve().parent))
    except ValueError:
        return str(path)
