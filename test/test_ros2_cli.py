"""The `ros2` command (ros2cli_lite) against a plain rclpy node in its own process.

Every test runs the command as a user would (`python -m ros2cli_lite ...`, a new process, the
same environment) and checks its output format and exit code against ros2cli's.
"""
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import INSTALL, spin_until

FOREIGN = Path(__file__).resolve().parent / 'foreign_node.py'
HZ_REPORT = re.compile(
    r'average rate: (\d+\.\d{3})\n\tmin: (\d+\.\d{3})s max: (\d+\.\d{3})s '
    r'std dev: \d+\.\d{5}s window: (\d+)')
# Fast DDS logs shared-memory port races of processes started together on stdout; that is the
# middleware's line, not the command's output, so it is dropped before comparing.
FASTDDS_SHM_NOISE = re.compile(r'^.*RTPS_TRANSPORT_SHM.*\n', re.M)


def ros2(*args, timeout=40):
    """Run `ros2 <args>` as its own process; return the CompletedProcess (text output)."""
    return ros2_all(args, timeout=timeout)[0]


def ros2_all(*commands, timeout=60):
    """Run several independent `ros2` commands at the same time; return their results in order."""
    procs = [
        subprocess.Popen([sys.executable, '-m', 'ros2cli_lite', *argv], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
        for argv in commands]
    results = []
    for argv, proc in zip(commands, procs):
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
            raise AssertionError(f'ros2 {" ".join(argv)} timed out:\n{out}\n{err}')
        results.append(subprocess.CompletedProcess(
            argv, proc.returncode, FASTDDS_SHM_NOISE.sub('', out), FASTDDS_SHM_NOISE.sub('', err)))
    return results


@pytest.fixture
def foreign(start_process, rclpy_node):
    """Start test/foreign_node.py and wait until the probe node discovers it."""
    proc = start_process(sys.executable, FOREIGN)
    seen = spin_until(rclpy_node, lambda: ('foreign_node', '/') in
                      rclpy_node.get_node_names_and_namespaces(), timeout=20.0)
    assert seen, 'foreign_node did not appear in the graph:\n' + proc.log()
    return proc


def test_node_topic_service_lists_and_node_info(foreign):
    listed, info, topics, bare, services, via_run, missing = ros2_all(
        ['node', 'list'], ['node', 'info', '/foreign_node'], ['topic', 'list', '-t'],
        ['topic', 'list'], ['service', 'list', '-t'],
        ['run', 'ros2cli_lite', 'ros2', 'node', 'list'],
        ['node', 'info', '/no_such_node', '--spin-time', '1'])
    assert listed.returncode == 0, listed.stderr
    names = listed.stdout.splitlines()
    assert '/foreign_node' in names
    assert not [n for n in names if n.startswith('/_ros2cli')], 'hidden nodes must not be listed'

    assert info.returncode == 0, info.stderr
    assert info.stdout.startswith(
        '/foreign_node\n  Subscribers:\n    /foreign/command: std_msgs/msg/String\n'
        '  Publishers:\n')
    assert '    /foreign/vector: geometry_msgs/msg/Vector3Stamped\n' in info.stdout
    assert '  Service Servers:\n    /foreign/trigger: std_srvs/srv/Trigger\n' in info.stdout
    assert info.stdout.endswith('  Service Clients:\n\n  Action Servers:\n\n  Action Clients:\n\n')

    assert topics.returncode == 0, topics.stderr
    assert '/foreign/vector [geometry_msgs/msg/Vector3Stamped]' in topics.stdout.splitlines()
    assert '/foreign/command [std_msgs/msg/String]' in topics.stdout.splitlines()
    assert '/foreign/vector' in bare.stdout.splitlines()

    assert services.returncode == 0, services.stderr
    lines = services.stdout.splitlines()
    assert '/foreign/trigger [std_srvs/srv/Trigger]' in lines
    assert '/foreign_node/set_parameters [rcl_interfaces/srv/SetParameters]' in lines
    assert lines == sorted(lines)

    assert via_run.returncode == 0, via_run.stderr
    assert '/foreign_node' in via_run.stdout.splitlines()

    assert missing.returncode == 1
    assert missing.stderr.strip() == "Unable to find node '/no_such_node'"


def test_topic_echo_once_prints_yaml_and_adapts_qos(foreign):
    echo, typed, strict, unknown = ros2_all(
        ['topic', 'echo', '--once', '/foreign/vector'],
        ['topic', 'echo', '--once', '--qos-reliability', 'best_effort', '--qos-depth', '1',
         '/foreign/vector', 'geometry_msgs/msg/Vector3Stamped', '--field', 'vector'],
        # A reliable subscription cannot match the best-effort publisher: nothing arrives.
        ['topic', 'echo', '--once', '--qos-reliability', 'reliable', '--timeout', '3',
         '/foreign/vector'],
        ['topic', 'echo', '/no/such/topic', '--spin-time', '1'])
    assert echo.returncode == 0, echo.stderr
    assert echo.stdout.startswith('header:\n  stamp:\n    sec: ')
    assert echo.stdout.endswith('---\n') and echo.stdout.count('---\n') == 1
    msg = yaml.safe_load(echo.stdout.split('---\n')[0])
    assert msg['header']['frame_id'] == 'foreign_frame'
    assert msg['vector']['y'] == 1.5 and msg['vector']['z'] == -1.25
    assert msg['vector']['x'] >= 1.0

    assert typed.returncode == 0, typed.stderr
    assert yaml.safe_load(typed.stdout.split('---\n')[0])['z'] == -1.25

    assert strict.returncode == 0, strict.stderr
    assert '---' not in strict.stdout

    assert unknown.returncode == 1
    assert 'Could not determine the type for the passed topic' in unknown.stderr


def test_topic_hz_reports_twenty_hz(foreign):
    hz, windowed = ros2_all(['topic', 'hz', '/foreign/vector', '--count', '2'],
                            ['topic', 'hz', '/foreign/vector', '--window', '5', '--count', '1'])
    assert hz.returncode == 0, hz.stderr
    reports = HZ_REPORT.findall(hz.stdout)
    assert len(reports) == 2, hz.stdout
    rate, low, high, window = reports[-1]
    assert 15.0 < float(rate) < 25.0
    # min/max are printed to 1 ms / 1000 (ros2cli's format): compare within that rounding
    # (a steady 20.003 Hz printed min 0.050 > 1 / 20.003 = 0.04999 once in CI).
    half_digit = 0.0005
    assert float(low) - half_digit <= 1.0 / float(rate) <= float(high) + half_digit
    assert int(window) >= 20
    assert HZ_REPORT.findall(windowed.stdout)[0][3] == '5'


def test_param_list_get_set_dump(foreign):
    gain, count, label, hidden, undeclared, absent = ros2_all(
        ['param', 'get', '/foreign_node', 'gain'], ['param', 'get', 'foreign_node', 'count_limit'],
        ['param', 'get', '/foreign_node', 'label'],
        ['param', 'get', '/foreign_node', 'label', '--hide-type'],
        ['param', 'get', '/foreign_node', 'undeclared'],
        ['param', 'get', '/no_such_node', 'gain', '--timeout', '1'])
    assert (gain.returncode, gain.stdout) == (0, 'Double value is: 1.5\n')
    assert count.stdout == 'Integer value is: 5\n'
    assert label.stdout == 'String value is: foreign\n'
    assert hidden.stdout == 'foreign\n'
    assert (undeclared.returncode, undeclared.stderr) == (1, 'Parameter not set\n')
    assert (absent.returncode, absent.stderr) == (1, 'Node not found\n')

    rejected, wrong_type = ros2_all(['param', 'set', '/foreign_node', 'gain', '-1.0'],
                                    ['param', 'set', '/foreign_node', 'count_limit', 'many'])
    assert rejected.returncode == 1
    assert rejected.stderr == 'Setting parameter failed: gain must be >= 0\n'
    assert wrong_type.returncode == 1
    assert wrong_type.stderr.startswith('Setting parameter failed: ')
    assert 'Wrong parameter type' in wrong_type.stderr
    assert ros2('param', 'get', '/foreign_node', 'gain').stdout == 'Double value is: 1.5\n'

    accepted = ros2('param', 'set', '/foreign_node', 'gain', '2.5')
    assert (accepted.returncode, accepted.stdout) == (0, 'Set parameter successful\n')
    after, listed, dump = ros2_all(
        ['param', 'get', '/foreign_node', 'gain'],
        ['param', 'list', '/foreign_node', '--param-type'], ['param', 'dump', '/foreign_node'])
    assert after.stdout == 'Double value is: 2.5\n'
    assert listed.returncode == 0, listed.stderr
    lines = listed.stdout.splitlines()
    assert '  gain (type: double)' in lines and '  count_limit (type: integer)' in lines
    assert lines == sorted(lines)
    assert dump.returncode == 0, dump.stderr
    assert dump.stdout.startswith('/foreign_node:\n  ros__parameters:\n')
    params = yaml.safe_load(dump.stdout)['/foreign_node']['ros__parameters']
    assert params['gain'] == 2.5 and params['count_limit'] == 5 and params['label'] == 'foreign'


def test_service_call_and_topic_pub(foreign):
    call = ros2('service', 'call', '/foreign/trigger', 'std_srvs/srv/Trigger')
    assert call.returncode == 0, call.stderr
    assert ("requester: making request: std_srvs.srv.Trigger_Request()\n\nresponse:\n"
            "std_srvs.srv.Trigger_Response(success=True, message='triggered 1')\n\n"
            ) in call.stdout
    again, bad, pub, not_dict, bad_field = ros2_all(
        ['service', 'call', '/foreign/trigger', 'std_srvs/srv/Trigger', '{}'],
        ['service', 'call', '/foreign/trigger', 'std_srvs/srv/NoSuchThing'],
        ['topic', 'pub', '--once', '/foreign/command', 'std_msgs/msg/String',
         '{data: hello-cli}'],
        ['topic', 'pub', '--once', '/x', 'std_msgs/msg/String', '[1, 2]'],
        ['topic', 'pub', '--once', '-w', '0', '/x', 'geometry_msgs/msg/Vector3', '{w: 1.0}'])
    assert "message='triggered 2'" in again.stdout
    assert (bad.returncode, bad.stderr) == (1, 'The passed service type is invalid\n')
    assert (not_dict.returncode, not_dict.stderr) == (
        1, 'The passed value needs to be a dictionary in YAML format\n')
    assert bad_field.returncode == 1
    assert bad_field.stderr.startswith('Failed to populate field: ')
    assert pub.returncode == 0, pub.stderr
    assert ("publisher: beginning loop\n"
            "publishing #1: std_msgs.msg.String(data='hello-cli')\n\n") in pub.stdout
    heard = ros2('topic', 'echo', '--once', '/foreign/heard')
    assert heard.stdout == "data: 'heard: hello-cli'\n---\n"
    deadline = time.monotonic() + 10.0
    while 'heard: hello-cli' not in foreign.log() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert 'heard: hello-cli' in foreign.log()

    times = ros2('topic', 'pub', '-t', '3', '-r', '20', '/foreign/command',
                 'std_msgs/msg/String', 'data: burst')
    assert times.returncode == 0, times.stderr
    assert times.stdout.count("std_msgs.msg.String(data='burst')") == 3


def test_run_resolves_from_the_colcon_install():
    lib = INSTALL / 'quad_attitude_control' / 'lib' / 'quad_attitude_control'
    executables = sorted(p.name for p in lib.iterdir() if p.is_file())
    assert executables, f'{lib} holds no executable: run `make build` first.'
    *runs, no_pkg, no_exe = ros2_all(
        *[['run', '--prefix', 'echo', 'quad_attitude_control', exe, '--ros-args', '-p',
           'rate:=5'] for exe in executables],
        ['run', 'no_such_package', 'x'], ['run', 'quad_attitude_control', 'no_such_executable'])
    for exe, run in zip(executables, runs):
        assert run.returncode == 0, run.stderr
        assert run.stdout == f'{lib / exe} --ros-args -p rate:=5\n'
    assert (no_pkg.returncode, no_pkg.stderr) == (1, "Package 'no_such_package' not found\n")
    assert (no_exe.returncode, no_exe.stderr) == (1, 'No executable found\n')


@pytest.mark.parametrize('argv', [
    ['bogus'], ['topic', 'frobnicate'], ['param', 'set', '/node'], ['topic', 'hz'],
    ['topic', 'pub', '/t', 'std_msgs/msg/String', '--rate', '-1'],
])
def test_bad_arguments_exit_with_argparse_code(argv):
    result = ros2(*argv)
    assert result.returncode == 2
    assert 'usage: ros2' in result.stderr and 'error:' in result.stderr
