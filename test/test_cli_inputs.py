"""
Wrong inputs end each command before the first flight: exit 2, one line naming the fix.

GIVEN a mistyped scenario or variant, a plant file that is not one, a missing bag WHEN compare,
tune, robustness or identify starts THEN it exits 2 with one line on stderr and no traceback
(demo and sim_graph: test_demo.py, test_sim_graph.py).
"""
import re
import subprocess
import sys

from conftest import ROOT
import pytest

CASES = [
    ('quad_experiments.compare', ['--scenario', 'pulsee'], "--scenario: Scenario 'pulsee'"),
    ('quad_experiments.compare', ['--variants', 'pid,pdi'], r'unknown variant\(s\) pdi'),
    ('quad_experiments.compare', ['--plant-params', 'config/tuned/pid.yaml'],
     'no `plant_sim: ros__parameters:`'),
    ('quad_experiments.robustness', ['--variants', 'pid,pdi'], r'unknown variant\(s\) pdi'),
    ('quad_experiments.robustness', ['--scenario', 'pulsee'], "Scenario 'pulsee' not found"),
    ('quad_tuning.tune', ['--variant', 'pid', '--scenario', 'pulsee'],
     "Scenario 'pulsee' not found"),
    ('quad_tuning.tune', ['--variant', 'pid,pdi'], "Unknown variant 'pdi'"),
    ('quad_tuning.tune', ['--variant', 'pid', '--plant-params', 'config/tuned/pid.yaml'],
     'no `plant_sim: ros__parameters:`'),
    ('quad_identification', ['results/no_such_bag', '--out', '/tmp/never.yaml'],
     'results/no_such_bag does not exist'),
    ('quad_identification', ['config', '--out', '/tmp/never.yaml', '--base',
                             'config/tuned/pid.yaml'], 'no `plant_sim: ros__parameters:`'),
]


@pytest.mark.parametrize('module,args,message', CASES)
def test_one_line_exit_2(module, args, message):
    proc = subprocess.run([sys.executable, '-m', module, *args], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert proc.returncode == 2, proc.stdout[-2000:] + proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(message, lines[0]), proc.stderr
    assert 'Traceback' not in proc.stderr
