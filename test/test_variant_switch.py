"""`ros2 param set /attitude_controller variant X` flies X with X's gains (issue 13, section 5).

Real controller processes; the switch is made with the project's `ros2 param set`, as a user
does, and the values are read back through the standard GetParameters service.
"""
import shutil
import subprocess

from conftest import ROOT, spin_until
import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters, SetParameters
import yaml

from quad_attitude_control.params import SPECS
from test_controller_node import _double, _string, NODE, Probe

# Serial (test/conftest.py, docs/testing.md): the bumpless switch, which judges 50 Hz commands
# flown on the wall clock (it failed beside 3 other workers on 2 cores in a clean-clone run,
# 2026-12-20). The other tests read parameters back, with no time bound: parallel pass.


def _tuned(variant, name):
    doc = yaml.safe_load((ROOT / 'config' / 'tuned' / f'{variant}.yaml').read_text())
    return doc['attitude_controller']['ros__parameters'][name]


def _get(probe, *names):
    cli = probe.node.create_client(GetParameters, f'{NODE}/get_parameters')
    assert spin_until(probe.node, cli.service_is_ready, 10.0)
    res = probe.call(cli, GetParameters.Request(names=list(names)))
    out = []
    for v in res.values:
        out.append({1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value,
                    8: list(v.double_array_value)}.get(v.type))
    return out


def _ros2(*args):
    return subprocess.run(['ros2', *args], capture_output=True, text=True, timeout=60)


@pytest.fixture
def controller(start_node, rclpy_node):
    def _start(*ros_args):
        node = start_node('quad_attitude_control', 'controller', '--ros-args', *ros_args)
        p = Probe(rclpy_node)
        p.wait_ready()
        p.process = node
        return p
    return _start


def test_start_and_switch_load_the_variants_gains_and_a_later_set_wins(controller):
    p = controller()
    # At start: the default variant (pid) with config/tuned/pid.yaml, not the declared defaults.
    variant, kp, source = _get(p, 'variant', 'roll.pid_kp', 'gains_file')
    assert (variant, source) == ('pid', 'config/tuned/pid.yaml')
    assert kp == _tuned('pid', 'roll.pid_kp') != SPECS['roll.pid_kp'].default
    res = _ros2('param', 'set', NODE, 'variant', 'it2_fopid')
    assert res.returncode == 0 and 'Set parameter successful' in res.stdout, res
    names = ['roll.kp', 'pitch.k2', 'yaw.lam', 'roll.mf_v1_centers']
    got = _get(p, 'variant', 'gains_file', *names)
    assert got[:2] == ['it2_fopid', 'config/tuned/it2_fopid.yaml']
    assert got[2:] == [_tuned('it2_fopid', n) for n in names]
    assert _ros2('param', 'set', NODE, 'roll.kp', '2.5').returncode == 0
    assert _get(p, 'roll.kp', 'pitch.kp') == [2.5, _tuned('it2_fopid', 'pitch.kp')]
    spin_until(p.node, lambda: 'gains from config/tuned/it2_fopid.yaml' in p.process.log(), 3)
    assert ('variant switched pid -> it2_fopid (bumpless), gains from '
            'config/tuned/it2_fopid.yaml') in p.process.log()


def test_values_given_at_start_and_in_the_switch_request_win(controller):
    p = controller('-p', 'variant:=it2_fopid', '-p', 'roll.kp:=1.25')
    assert _get(p, 'roll.kp', 'pitch.kp') == [1.25, _tuned('it2_fopid', 'pitch.kp')]
    # ros2 param set sends one parameter a request; a client may send variant with gains.
    req = SetParameters.Request(parameters=[_string('variant', 'adaptive_it2_fopid'),
                                            _double('roll.gamma_p', 0.125)])
    cli = p.set_cli
    res = p.call(cli, req)
    assert all(r.successful for r in res.results), res
    got = _get(p, 'variant', 'roll.gamma_p', 'pitch.gamma_p', 'roll.kp')
    assert got == ['adaptive_it2_fopid', 0.125, _tuned('adaptive_it2_fopid', 'pitch.gamma_p'),
                   _tuned('adaptive_it2_fopid', 'roll.kp')]


def test_switch_to_a_variant_without_gains_is_refused_with_the_reason(controller, tmp_path):
    gains = tmp_path / 'gains'
    gains.mkdir()
    for v in ('pid', 'it2_fopid'):
        shutil.copy(ROOT / 'config' / 'tuned' / f'{v}.yaml', gains / f'{v}.yaml')
    p = controller('-p', f'gains_search_path:={gains}')
    assert _get(p, 'gains_file')[0] == str(gains / 'pid.yaml')
    res = _ros2('param', 'set', NODE, 'variant', 'adaptive_it2_fopid')
    assert res.returncode == 1
    assert "No gains for variant 'adaptive_it2_fopid'" in res.stdout + res.stderr, res
    assert str(gains / 'adaptive_it2_fopid.yaml') in res.stdout + res.stderr
    assert _get(p, 'variant', 'gains_file') == ['pid', str(gains / 'pid.yaml')]
    # Nobody but the node sets gains_file.
    res = _ros2('param', 'set', NODE, 'gains_file', 'config/tuned/it2_fopid.yaml')
    assert res.returncode == 1 and 'set by the node' in res.stdout + res.stderr
    # An empty search path keeps the current values on a switch (the law as before).
    assert _ros2('param', 'set', NODE, 'gains_search_path', '').returncode == 0
    assert _ros2('param', 'set', NODE, 'variant', 'adaptive_it2_fopid').returncode == 0
    assert _get(p, 'variant', 'gains_file', 'roll.kp') == [
        'adaptive_it2_fopid', '', SPECS['roll.kp'].default]


@pytest.mark.serial
def test_switch_with_the_loaded_gains_is_bumpless(controller):
    p = controller('-p', 'roll.torque_limit:=0.3', '-p', 'pitch.torque_limit:=0.3')
    request = SetParameters.Request(parameters=[_string('variant', 'adaptive_it2_nl_fopid')])
    sent = set(p.run(2.0, action=(50, lambda: p.set_cli.call_async(request)),
                     roll=0.05, rates=(0.1, 0.0, 0.0)))
    assert p.futures[0].done() and p.futures[0].result().results[0].successful
    assert _get(p, 'roll.kp', 'roll.torque_limit') == [
        _tuned('adaptive_it2_nl_fopid', 'roll.kp'), 0.3]
    esc = {s: e for _, s, e in p.esc if s in sent}
    fuzzy = {m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec:
             m.position[m.name.index('roll.w')] != 0.0 for m in p.state}
    stamps = sorted(esc)
    switch = next(i for i, s in enumerate(stamps) if fuzzy.get(s))
    assert 10 < switch < len(stamps) - 10
    seq = np.array([esc[s] for s in stamps])
    jumps = np.max(np.abs(np.diff(seq, axis=0)), axis=1)
    assert jumps[switch - 1] <= jumps[switch] + 1.0, jumps[switch - 3:switch + 3]
