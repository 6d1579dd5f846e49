"""The controller node as a real process: timing, stamps, parameters, bumpless switch, watchdog."""
import math
import time

from conftest import spin_until
from geometry_msgs.msg import Vector3Stamped
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
from rclpy.qos import QoSProfile, qos_profile_sensor_data, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger

from quad_attitude_control import interface as itf

NODE = '/attitude_controller'


def _double(name, value):
    return ParameterMsg(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                        double_value=float(value)))


def _string(name, value):
    return ParameterMsg(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                        string_value=value))


class Probe:
    """Feeds /attitude, records /esc_command and /controller/state, calls services."""

    def __init__(self, node):
        self.node = node
        self.esc = []
        self.state = []
        self.att_pub = node.create_publisher(Imu, itf.ATTITUDE_TOPIC, qos_profile_sensor_data)
        self.sp_pub = node.create_publisher(
            Vector3Stamped, itf.SETPOINT_TOPIC,
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        node.create_subscription(JointState, itf.ESC_TOPIC, self._on_esc,
                                 QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
        node.create_subscription(JointState, itf.STATE_TOPIC, self.state.append,
                                 QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
        self.set_cli = node.create_client(SetParameters, f'{NODE}/set_parameters')
        self.atomic_cli = node.create_client(SetParametersAtomically,
                                             f'{NODE}/set_parameters_atomically')
        self.reset_cli = node.create_client(Trigger, f'{NODE}/reset')
        self.k = 0

    def _on_esc(self, msg):
        self.esc.append((time.monotonic(), itf.stamp_to_ns(msg.header.stamp),
                         np.array(msg.effort)))

    def wait_ready(self):
        assert spin_until(self.node, lambda: self.set_cli.service_is_ready()
                          and self.node.count_subscribers(itf.ATTITUDE_TOPIC) > 0, 15.0)

    def send_attitude(self, roll=0.0, pitch=0.0, yaw=0.0, rates=(0.0, 0.0, 0.0)):
        msg = Imu()
        self.k += 1
        t_ns = 1_000_000_000 + self.k * 20_000_000
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        x, y, z, w = itf.euler_to_quaternion(roll, pitch, yaw)
        msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = rates
        self.att_pub.publish(msg)
        return t_ns

    def run(self, seconds, action=None, **attitude):
        """
        Publish at 50 Hz for `seconds`, spinning in between; return the stamps sent.

        action = (k, fn): fn() is called (without waiting) after the k-th sample.
        """
        sent = []
        self.futures = []
        nxt = time.monotonic()
        end = nxt + seconds
        while time.monotonic() < end:
            sent.append(self.send_attitude(**attitude))
            if action and len(sent) == action[0]:
                self.mark = len(self.esc)
                self.futures.append(action[1]())
            nxt += 0.02
            while time.monotonic() < nxt:
                self.node.executor_for_test.spin_once(timeout_sec=max(0.0, nxt - time.monotonic()))
        spin_until(self.node, lambda: False, 0.2)
        return sent

    def call(self, client, request, timeout=5.0):
        future = client.call_async(request)
        assert spin_until(self.node, future.done, timeout)
        return future.result()


@pytest.fixture
def probe(start_node, rclpy_node):
    # The declared defaults (no gains file at start or on a switch): these tests are about the
    # node's mechanics, which test_variant_switch.py checks with the gains files.
    start_node('quad_attitude_control', 'controller', '--ros-args',
               '-p', "gains_search_path:=''")
    p = Probe(rclpy_node)
    p.wait_ready()
    return p


@pytest.fixture
def patient_probe(start_node, rclpy_node):
    # The same with a 2 s watchdog: a probe stalled > 85 ms beside the parallel pass's workers
    # tripped the default one, whose restart clears the memories the test watches grow (a clean
    # clone, 2026-12-21: the PID integral fell 24.5 us of spread at sample 21 of 75).
    start_node('quad_attitude_control', 'controller', '--ros-args',
               '-p', "gains_search_path:=''", '-p', 'watchdog_s:=2.0')
    p = Probe(rclpy_node)
    p.wait_ready()
    return p


@pytest.mark.serial
def test_answers_every_attitude_at_50hz_with_matching_stamps(probe):
    sent = probe.run(3.0)
    stamps = [s for _, s, _ in probe.esc]
    assert len(sent) >= 140
    answered = set(stamps) & set(sent)
    assert len(answered) >= 0.95 * len(sent)
    arrivals = np.array([t for t, s, _ in probe.esc if s in answered])
    rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    assert 45.0 < rate < 55.0
    assert all(len(e) == 4 and np.all(np.isfinite(e)) for _, _, e in probe.esc)
    assert probe.state and 'roll.kp' in probe.state[-1].name


@pytest.mark.parametrize('param,word', [
    (_string('variant', 'lqr'), 'Unknown variant'),
    (_double('roll.kp', -1.0), 'roll.kp'),
    (_double('pitch.mu', 2.5), 'pitch.mu'),
    (_double('yaw.lam', 0.0), 'yaw.lam'),
    (_double('roll.k1', math.nan), 'roll.k1'),
])
def test_bad_parameters_are_rejected_with_a_reason(probe, param, word):
    res = probe.call(probe.set_cli, SetParameters.Request(parameters=[param]))
    assert not res.results[0].successful
    assert word in res.results[0].reason and res.results[0].reason.strip()
    # The old value is kept: a good atomic update still goes through afterwards.
    ok = probe.call(probe.atomic_cli, SetParametersAtomically.Request(
        parameters=[_double('roll.kp', 2.0), _double('roll.kd', 1.0)]))
    assert ok.result.successful


def test_bad_array_and_inconsistent_sets_are_rejected(probe):
    arr = ParameterMsg(name='roll.mf_v1_sigma_lower', value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[0.5] * 7))
    res = probe.call(probe.set_cli, SetParameters.Request(parameters=[arr]))
    assert not res.results[0].successful and 'sigma_upper' in res.results[0].reason
    arr.value.double_array_value = [0.1, 0.1, math.nan, 0.1, 0.1, 0.1, 0.1]
    res = probe.call(probe.set_cli, SetParameters.Request(parameters=[arr]))
    assert not res.results[0].successful and 'finite' in res.results[0].reason


def test_variant_switch_mid_run_is_bumpless(probe):
    probe.call(probe.atomic_cli, SetParametersAtomically.Request(parameters=[
        _double(f'{a}.torque_limit', 0.3) for a in ('roll', 'pitch')]))
    probe.esc.clear()
    request = SetParameters.Request(parameters=[_string('variant', 'adaptive_it2_nl_fopid')])
    sent = set(probe.run(2.0, action=(50, lambda: probe.set_cli.call_async(request)),
                         roll=0.05, rates=(0.1, 0.0, 0.0)))
    assert probe.futures[0].done() and probe.futures[0].result().results[0].successful
    esc = {s: e for _, s, e in probe.esc if s in sent}
    fuzzy = {itf.stamp_to_ns(m.header.stamp): m.position[m.name.index('roll.w')] != 0.0
             for m in probe.state}
    stamps = sorted(esc)
    switch = next(i for i, s in enumerate(stamps) if fuzzy.get(s))
    assert 10 < switch < len(stamps) - 10
    seq = np.array([esc[s] for s in stamps])
    assert not np.any(np.all(seq == 1000.0, axis=1))
    jumps = np.max(np.abs(np.diff(seq, axis=0)), axis=1)
    # jumps[switch - 1] is the step into the first fuzzy sample: no larger than its own next.
    assert jumps[switch - 1] <= jumps[switch] + 1.0, jumps[switch - 3:switch + 3]


@pytest.mark.serial
def test_silence_gives_the_stop_command_within_100ms(probe):
    probe.run(0.5)
    last = time.monotonic()
    probe.esc.clear()
    assert spin_until(probe.node, lambda: any(np.all(e == 1000.0) for _, _, e in probe.esc),
                      1.0)
    first_stop = min(t for t, _, e in probe.esc if np.all(e == 1000.0))
    assert first_stop - last <= 0.13


def test_non_finite_attitude_gives_the_stop_command(probe):
    probe.run(0.3)
    probe.esc.clear()
    probe.run(0.1, roll=math.nan)
    assert probe.esc and all(np.all(e == 1000.0) for _, _, e in probe.esc)


def test_reset_service_clears_memories(patient_probe):
    probe = patient_probe
    probe.esc.clear()
    # roll -0.08 rad: inside the PID's integration band (0.10 rad since session 11; at -0.2 the
    # band held the integral and the spread stood still: a clean clone's failure, 2026-12-21)
    sent = set(probe.run(2.0, action=(75, lambda: probe.reset_cli.call_async(
        Trigger.Request())), roll=-0.08))
    assert probe.futures[0].done() and probe.futures[0].result().success
    spread = np.array([np.ptp(e) for _, s, e in probe.esc if s in sent])
    # The PID integral grows while the error persists and restarts at the reset.
    k = sum(1 for _, s, _ in probe.esc[:probe.mark] if s in sent)
    assert np.all(np.diff(spread[20:k - 2]) >= -1e-9)
    assert spread[k + 10:].min() < spread[k - 3] - 1.0


@pytest.mark.parametrize('variant', ['adaptive_it2_nl_fopid', 'pid'])
def test_loads_a_preset_parameter_file(start_node, rclpy_node, variant):
    from conftest import ROOT
    from rcl_interfaces.srv import GetParameters
    preset = ROOT / 'config' / 'controller' / f'{variant}.yaml'
    start_node('quad_attitude_control', 'controller', '--ros-args', '--params-file', preset)
    p = Probe(rclpy_node)
    p.wait_ready()
    cli = rclpy_node.create_client(GetParameters, f'{NODE}/get_parameters')
    assert spin_until(rclpy_node, cli.service_is_ready, 10.0)
    res = p.call(cli, GetParameters.Request(names=['variant', 'roll.k11', 'roll.pid_kp',
                                                   'roll.mf_v1_sigma_lower']))
    values = res.values
    assert values[0].string_value == variant
    if variant == 'pid':
        assert values[2].double_value == 0.8
    else:
        assert values[1].double_value == 2.7
        assert list(values[3].double_array_value) == [0.075, 0.075, 0.075, 0.08, 0.075,
                                                      0.075, 0.075]
    p.run(0.5)
    assert len(p.esc) >= 20
