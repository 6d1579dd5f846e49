"""
The demo's inputs and output folder (no graph flown).

GIVEN a mistyped scenario, variant, plant file or namespace WHEN the demo checks its options
THEN one InputError names it; GIVEN another scenario THEN its own folder; GIVEN a folder of an
earlier run THEN its bags and figures are gone before the new run; the paper's Table 5 only on
pulse; the code commit in report.json.
"""
import json
import subprocess

import pytest

from quad_attitude_control.paths import config_dir, results_dir
from quad_experiments import demo_inputs, demo_run, provenance, report
from quad_plant_sim.inputs import InputError


def args(**kw):
    return demo_run.parse_args([a for k, v in kw.items()
                                for a in (f'--{k.replace("_", "-")}', str(v))])


def test_every_input_checked_with_one_sentence():
    variants, scenario, plant, ns = demo_inputs.check(args(variants='pid,it2_fopid',
                                                           namespace='/stand2'))
    assert variants == ['pid', 'it2_fopid'] and scenario.duration_s > 0 and ns == 'stand2'
    assert plant == config_dir() / 'plant_sim.yaml'
    bad = [({'scenario': 'pulsee'}, "--scenario: Scenario 'pulsee' not found"),
           ({'variants': 'it2_fopid,pdi'}, r'--variants: unknown variant\(s\) pdi'),
           ({'plant_params': config_dir() / 'tuned' / 'pid.yaml'}, 'no `plant_sim'),
           ({'plant_params': 'nowhere.yaml'}, 'does not exist'),
           ({'namespace': 'stand-2'}, 'not a ROS namespace')]
    for kw, message in bad:
        with pytest.raises(InputError, match=message):
            demo_inputs.check(args(**kw))


def test_each_scenario_has_its_folder_and_a_rerun_starts_clean(tmp_path):
    assert demo_inputs.default_out('pulse') == results_dir() / 'demo'
    assert demo_inputs.default_out('hold') == results_dir() / 'demo-hold'
    assert demo_inputs.default_out('config/scenarios/yaw_step.yaml').name == 'demo-yaw_step'
    (tmp_path / 'bags' / 'it2_nl_fopid').mkdir(parents=True)
    for name in ('report.json', 'fig7_attitude.png', 'notes.txt'):
        (tmp_path / name).write_text('old')
    demo_inputs.clean_out(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['notes.txt']   # the user's file stays


def results():
    axes = {a: {'iae': 1.0, 'mae': 2.0, 'rmse': 3.0} for a in report.AXES}
    return {'it2_fopid': axes, 'pid': {a: dict(v, iae=2.0) for a, v in axes.items()}}


def test_paper_table_only_for_the_paper_scenario(tmp_path):
    assert 'Paper Table 5' in report.table_text(results(), 'pulse')
    text = report.table_text(results(), 'hold', with_paper=False)
    assert 'Paper Table 5' not in text and 'paper text' not in text
    assert 'PID baseline' in text and '100.0' in text          # pid's IAE change vs it2_fopid
    doc = report.write_json(tmp_path / 'r.json', results(), {}, paper=False)
    assert 'paper_table5' not in doc and 'paper_table5' not in json.loads(
        (tmp_path / 'r.json').read_text())


def test_report_json_names_the_code_commit_and_dirty_flag(tmp_path):
    code = provenance.code_version()
    head = subprocess.run(['git', '-C', str(config_dir()), 'rev-parse', 'HEAD'],
                          capture_output=True, text=True).stdout.strip()
    assert code['commit'] == head and isinstance(code['dirty'], bool)
    assert provenance.code_version(tmp_path) == {'commit': None, 'dirty': None}
