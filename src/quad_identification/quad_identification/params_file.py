"""
The files identification reads and writes: controller gains and plant_sim parameter files.

The written plant file is the base file (config/plant_sim.yaml by default) with the identified
values put in: `plant_sim: ros__parameters:`, nested as the base, so `plant_sim --params-file`,
the batch evaluator (`Episodes(plant_params=...)`) and `quad_tuning.tune --plant-params` load it
as they load the default.
"""
from pathlib import Path

import yaml

from quad_attitude_control.paths import config_dir

from quad_tuning.outputs import load_parameter_file

NODE = 'plant_sim'


def controller_params(name_or_path):
    """Return (variant, flat parameters) of a controller file: a name in config/controller."""
    path = Path(name_or_path)
    if not path.suffix:
        path = config_dir() / 'controller' / f'{name_or_path}.yaml'
    if not path.is_file():
        raise ValueError(f'Controller file {path} not found; give a path or a name in '
                         f'{config_dir() / "controller"}.')
    params = load_parameter_file(path)
    return params.get('variant', 'pid'), params


def base_plant_file(path=None):
    """Return the plant parameter file to start from (config/plant_sim.yaml by default)."""
    path = Path(path) if path else config_dir() / 'plant_sim.yaml'
    if not path.is_file():
        raise ValueError(f'Plant parameter file {path} not found.')
    return path


def load_plant_params(path):
    """Return the flat plant parameters (model constants only) of a plant_sim file."""
    from quad_plant_sim.params import BY_NAME
    if not Path(path).is_file():
        raise ValueError(f'Plant parameter file {path} not found; write one with '
                         '`python -m quad_identification BAG --out FILE` or pass '
                         'config/plant_sim.yaml.')
    return {k: v for k, v in load_parameter_file(path, NODE).items() if k in BY_NAME}


def write_plant_file(path, base_path, values, header):
    """Write `values` (flat names) into a copy of the base file's nested parameters."""
    doc = yaml.safe_load(Path(base_path).read_text()) or {}
    section = None
    for key in (NODE, '/' + NODE):
        if isinstance(doc.get(key), dict) and 'ros__parameters' in doc[key]:
            section = doc[key]['ros__parameters']
    if section is None:
        raise ValueError(f'{base_path} has no `{NODE}: ros__parameters:` section.')
    for name, value in values.items():
        node = section
        *parents, leaf = name.split('.')
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = int(value) if name == 'sensor.delay_samples' else float(value)
    text = ''.join(f'# {line}\n'.rstrip(' \n') + '\n' for line in header.splitlines())
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text + yaml.safe_dump(doc, sort_keys=False, width=99))
    return Path(path)
