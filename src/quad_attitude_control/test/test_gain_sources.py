"""gain_sources: where a variant's gains come from (config/tuned, then the presets)."""
import pytest

from quad_attitude_control import gain_sources as gs
from quad_attitude_control.paths import config_dir


def _write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_default_path_finds_the_tuned_file_first_then_the_preset(tmp_path):
    path, gains = gs.load('it2_fopid', gs.DEFAULT_SEARCH_PATH)
    assert path == config_dir() / 'tuned' / 'it2_fopid.yaml'
    assert 'variant' not in gains and 'roll.kp' in gains
    only_preset = f'{tmp_path}:controller'
    assert gs.find('pid', only_preset) == config_dir() / 'controller' / 'pid.yaml'
    assert gs.display(config_dir() / 'tuned' / 'pid.yaml') == 'config/tuned/pid.yaml'


def test_a_variant_without_a_file_names_where_it_looked(tmp_path):
    with pytest.raises(gs.GainsError) as err:
        gs.load('pid', f'{tmp_path}/a:{tmp_path}/b')
    assert f'{tmp_path}/a/pid.yaml, {tmp_path}/b/pid.yaml' in str(err.value)
    with pytest.raises(gs.GainsError, match='empty path'):
        gs.load('pid', '')


def test_nested_names_flatten_and_bad_files_are_refused(tmp_path):
    _write(tmp_path / 'pid.yaml', 'attitude_controller:\n  ros__parameters:\n'
           '    variant: pid\n    roll: {pid_kp: 1.5, pid_kd: 0.1}\n')
    assert gs.load('pid', str(tmp_path))[1] == {'roll.pid_kp': 1.5, 'roll.pid_kd': 0.1}
    _write(tmp_path / 'it2_fopid.yaml', 'attitude_controller:\n  ros__parameters:\n'
           '    variant: pid\n')
    with pytest.raises(gs.GainsError, match="is for variant 'pid'"):
        gs.load('it2_fopid', str(tmp_path))
    _write(tmp_path / 'it2_nl_fopid.yaml', '/**:\n  ros__parameters:\n    roll.lam: 2.5\n')
    with pytest.raises(gs.GainsError, match='fractional order'):
        gs.load('it2_nl_fopid', str(tmp_path))
    _write(tmp_path / 'adaptive_it2_fopid.yaml', 'other_node:\n  ros__parameters: {}\n')
    with pytest.raises(gs.GainsError, match='no `attitude_controller: ros__parameters:`'):
        gs.load('adaptive_it2_fopid', str(tmp_path))
    _write(tmp_path / 'adaptive_it2_nl_fopid.yaml', 'a: [b\n')
    with pytest.raises(gs.GainsError, match='cannot be read as YAML'):
        gs.load('adaptive_it2_nl_fopid', str(tmp_path))
