"""Command-line inputs checked before anything flies: one sentence naming the input and fix."""
import pytest

from quad_attitude_control.paths import config_dir
from quad_plant_sim import inputs


def test_variants_in_order_and_unknown_named():
    assert inputs.variants('pid, it2_fopid,') == ['pid', 'it2_fopid']
    with pytest.raises(inputs.InputError, match=r'--variants: unknown variant\(s\) pdi;'):
        inputs.variants('it2_fopid,pdi')
    with pytest.raises(inputs.InputError, match='at least 2'):
        inputs.variants('pid', minimum=2)


def test_parameter_files_need_their_node_section(tmp_path):
    plant = config_dir() / 'plant_sim.yaml'
    gains = config_dir() / 'tuned' / 'pid.yaml'
    assert inputs.plant_file(plant) == plant
    assert inputs.gains_file(gains) == gains
    with pytest.raises(inputs.InputError, match='no `plant_sim: ros__parameters:` section'):
        inputs.plant_file(gains)
    with pytest.raises(inputs.InputError, match='does not exist'):
        inputs.gains_file(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('plant_sim: [unclosed\n')
    with pytest.raises(inputs.InputError, match='not valid YAML'):
        inputs.plant_file(bad)


def test_namespace_and_scenario():
    assert inputs.namespace('/stand2/') == 'stand2'
    assert inputs.namespace('') == ''
    for bad in ('2stand', 'stand-2', 'a//b'):
        with pytest.raises(inputs.InputError, match='not a ROS namespace'):
            inputs.namespace(bad)
    scenarios = config_dir() / 'scenarios'
    assert inputs.scenario_file('pulse', scenarios) == scenarios / 'pulse.yaml'
    with pytest.raises(inputs.InputError, match="scenario 'pulsee' not found.*pulse_10min"):
        inputs.scenario_file('pulsee', scenarios)


def test_report_prints_one_line_and_returns_2(capsys):
    assert inputs.report('prog', inputs.InputError('x is wrong; fix x.')) == 2
    assert capsys.readouterr().err == 'prog: x is wrong; fix x.\n'
