"""`ros2 run quad_plant_sim sim_graph`: a params file's variant wins unless --variant is given.

The graph is started as the README writes it (through `ros2 run`), and the controller's
variant and gains file are read back through its parameter services.
"""
import os
import re
import signal
import subprocess
import sys
import time

from conftest import ROOT, spin_until
import pytest
from rcl_interfaces.srv import GetParameters


def _controller_values(node, names, timeout=30.0):
    cli = node.create_client(GetParameters, '/attitude_controller/get_parameters')
    assert spin_until(node, cli.service_is_ready, timeout), 'no /attitude_controller'
    future = cli.call_async(GetParameters.Request(names=names))
    assert spin_until(node, future.done, 10.0)
    return [v.string_value for v in future.result().values]


@pytest.mark.parametrize('extra,variant,gains', [
    ([], 'pid', ''),
    (['--variant', 'it2_fopid'], 'it2_fopid', 'config/tuned/it2_fopid.yaml'),
])
def test_params_file_variant_wins_unless_variant_is_given(start_process, rclpy_node, extra,
                                                          variant, gains):
    graph = start_process('ros2', 'run', 'quad_plant_sim', 'sim_graph', '--mode', 'lockstep',
                          '--no-player', '--params-file', str(ROOT / 'config/tuned/pid.yaml'),
                          *extra)
    got = _controller_values(rclpy_node, ['variant', 'gains_file'])
    assert got == [variant, gains], graph.log()
    assert 'started setpoint_player' not in graph.log()
    assert graph.alive()


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_sigint_stops_every_node_also_when_started_in_the_background(tmp_path):
    """A shell's background job starts with SIGINT ignored; sim_graph must still stop on it."""
    log = tmp_path / 'sim_graph.log'
    script = (f'ros2 run quad_plant_sim sim_graph --mode lockstep --no-player > {log} 2>&1 & '
              'echo $!; wait')
    shell = subprocess.Popen(['bash', '-c', script], stdout=subprocess.PIPE, text=True,
                             start_new_session=True)
    graph = int(shell.stdout.readline())
    children = []
    try:
        deadline = time.monotonic() + 30
        while len(children) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
            children = [int(p) for p in re.findall(r'started \w+ \(pid (\d+)\)',
                                                   log.read_text() if log.exists() else '')]
        assert len(children) == 2, log.read_text()
        os.kill(graph, signal.SIGINT)
        shell.wait(timeout=20)
        assert not any(_alive(p) for p in children), log.read_text()
        assert 'sim_graph: stopping' in log.read_text()
    finally:
        for pid in [graph, *children]:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
        if shell.poll() is None:
            shell.kill()


@pytest.mark.parametrize('args,message', [
    (['--variant', 'pdi'], r"--variant: unknown variant\(s\) pdi"),
    (['--scenario', 'pulsee'], "--scenario: scenario 'pulsee' not found"),
    (['--params-file', 'config/plant_sim.yaml'], 'no `attitude_controller: ros__parameters:`'),
    (['--plant-file', 'config/tuned/pid.yaml'], 'no `plant_sim: ros__parameters:`'),
    (['--namespace', '2stand'], 'not a ROS namespace'),
])
def test_wrong_input_one_line_exit_2_nothing_started(args, message):
    proc = subprocess.run([sys.executable, '-m', 'quad_plant_sim.sim_graph', *args],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert 'Traceback' not in proc.stderr and 'started' not in proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(message, lines[0]), proc.stderr


def test_a_node_that_dies_stops_the_others_and_exits_non_zero():
    proc = subprocess.Popen([sys.executable, '-m', 'quad_plant_sim.sim_graph', '--mode',
                             'lockstep', '--no-player'], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    pids = {}
    try:
        for line in proc.stdout:
            found = re.search(r'started (\w+) \(pid (\d+)\)', line)
            if found:
                pids[found.group(1)] = int(found.group(2))
            if len(pids) == 2:
                break
        os.kill(pids['attitude_controller'], signal.SIGKILL)
        rest = proc.stdout.read()
        assert proc.wait(timeout=30) == 1, rest
        assert not _alive(pids['plant_sim']), rest
        assert 'attitude_controller (code -9) failed' in rest, rest
    finally:
        for pid in pids.values():
            if _alive(pid):
                os.killpg(pid, signal.SIGKILL)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
