"""Where the project's editable files live: config/ (parameter files, scenarios, tuned gains)."""
import os
from pathlib import Path


def config_dir():
    """Return the config/ folder: $QUAD_CONFIG_DIR, else the repository's config/ beside src/."""
    env = os.environ.get('QUAD_CONFIG_DIR')
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / 'config').is_dir() and (parent / 'src').is_dir():
            return parent / 'config'
    raise FileNotFoundError(
        'The config/ folder was not found; set QUAD_CONFIG_DIR to the project config folder.')


def results_dir():
    """Return results/ beside config/ (created on demand by the writers)."""
    return config_dir().parent / 'results'


def named_config(folder, name_or_path):
    """Return config/<folder>/<name>.yaml for a bare name, or `name_or_path` itself as a Path."""
    p = Path(name_or_path)
    if p.suffix in ('.yaml', '.yml') or p.exists():
        return p
    return config_dir() / folder / f'{name_or_path}.yaml'
