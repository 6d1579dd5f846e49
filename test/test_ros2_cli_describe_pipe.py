"""`ros2 param describe` in ros2cli's format, and every verb quiet on a closed pipe.

GIVEN real nodes (the controller, whose parameters all carry a descriptor, and a plain rclpy
node) WHEN `ros2 param describe` runs THEN it prints ros2cli's block per parameter; WHEN a verb's
reader closes the pipe (`| head`) THEN the verb exits 0 with nothing on stderr.
"""
import subprocess
import sys

from conftest import spin_until
import pytest

from quad_attitude_control.params import SPECS
from test_ros2_cli import foreign, ros2  # noqa: F401 (fixture)


@pytest.fixture
def controller(start_node, rclpy_node):
    start_node('quad_attitude_control', 'controller')
    assert spin_until(rclpy_node, lambda: ('attitude_controller', '/') in
                      rclpy_node.get_node_names_and_namespaces(), timeout=20.0)


def test_param_describe_prints_ros2clis_block(controller, foreign):  # noqa: F811
    res = ros2('param', 'describe', '/attitude_controller', 'roll.kp', 'variant')
    assert res.returncode == 0, res.stderr
    kp = SPECS['roll.kp']
    assert res.stdout == (
        'Parameter name: roll.kp\n'
        '  Type: double\n'
        f'  Description: {kp.text()}\n'
        '  Constraints:\n'
        f'    Min value: {float(kp.lo)}\n'
        f'    Max value: {float(kp.hi)}\n'
        'Parameter name: variant\n'
        '  Type: string\n'
        f'  Description: {SPECS["variant"].text()}\n'
        '  Constraints:\n')
    res = ros2('param', 'describe', '/foreign_node', 'gain')
    assert (res.returncode, res.stdout) == (0, 'Parameter name: gain\n  Type: double\n'
                                               '  Constraints:\n')
    res = ros2('param', 'describe', '/no_such_node', 'gain', '--timeout', '1')
    assert (res.returncode, res.stderr.strip()) == (1, 'Node not found')


@pytest.mark.parametrize('verb', [
    'topic echo /foreign/vector',
    'topic hz /foreign/vector',
    'node info /foreign_node',
    'param list /foreign_node',
])
def test_verbs_exit_quietly_when_the_reader_closes_the_pipe(foreign, verb, tmp_path):  # noqa
    err = tmp_path / 'stderr'
    script = (f'{sys.executable} -m ros2cli_lite {verb} 2>{err} | head -n 1 >/dev/null; '
              'echo "rc=${PIPESTATUS[0]}"')
    res = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=60)
    assert res.stdout.strip() == 'rc=0', (res.stdout, err.read_text())
    assert 'Traceback' not in err.read_text() and 'BrokenPipe' not in err.read_text()
