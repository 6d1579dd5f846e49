"""The /gwo_tuner node as a real process: a small batch study writes loadable tuned files."""
import json
import time


def test_gwo_tuner_node_runs_a_small_study(start_node, tmp_path):
    node = start_node('quad_tuning', 'gwo_tuner', '--ros-args', '-p', 'variant:=pid',
                      '-p', 'agents:=5', '-p', 'iterations:=3', '-p', 'runs:=2',
                      '-p', 'seed:=4', '-p', f'out_dir:={tmp_path}')
    deadline = time.monotonic() + 240
    while node.alive() and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not node.alive(), 'gwo_tuner did not finish within 240 s'
    assert node.proc.returncode == 0, node.log()
    summary = json.loads((tmp_path / 'pid.summary.json').read_text())
    assert summary['command'].startswith('ros2 run quad_tuning gwo_tuner')
    assert summary['evaluations'] == 5 * 3 * 2
    assert 'iteration 3/3' in node.log()
    text = (tmp_path / 'pid.yaml').read_text()
    assert 'attitude_controller:' in text and 'ros__parameters:' in text


def test_gwo_tuner_rejects_a_bad_variant(start_node):
    node = start_node('quad_tuning', 'gwo_tuner', '--ros-args', '-p', 'variant:=lqr')
    deadline = time.monotonic() + 60
    while node.alive() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert node.proc.returncode == 2
    assert 'Unknown variant' in node.log()
