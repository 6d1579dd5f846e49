"""
plant_sim takes /esc_command by joint name and treats a bad command as a fault, as the bridge.

Issue 23 follow-up (DESIGN section 3: the controller cannot tell plant_sim from serial_bridge):
both nodes read a command with quad_attitude_control.command_check. Real processes (conftest):
plant_sim in lockstep or real time; this probe is the controller, answering every lockstep
sample itself so it knows exactly which pulses each step was given.
"""
import math
import time

from conftest import ROOT, spin_until
import pytest
import numpy as np

PLANT_FILE = str(ROOT / 'config' / 'plant_sim.yaml')
RATE_HZ = 50.0
NAMES = ('esc1', 'esc2', 'esc3', 'esc4')


def _plant(start_node, mode):
    return start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
                      '-p', f'mode:={mode}', '-p', 'sensor.noise:=false',
                      '-p', f'rate_hz:={RATE_HZ}')


class Driver:
    """The probe as a lockstep controller: answers each /attitude sample with `command(k)`."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu, JointState
        from std_srvs.srv import SetBool, Trigger
        from quad_attitude_control import interface, wire
        self.node, self.itf, self.wire, self.JointState = node, interface, wire, JointState
        self.SetBool, self.Trigger = SetBool, Trigger
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(Imu, '/attitude', self._att, reliable, raw=True)
        self.pub = node.create_publisher(JointState, '/esc_command', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self.diag = []
        node.create_subscription(DiagnosticArray, '/diagnostics', self._diag, 10)
        self.reset_client = node.create_client(Trigger, '/plant_sim/reset')
        self.pause_client = node.create_client(SetBool, '/plant_sim/pause')
        self.t0, self.command, self.flown = None, None, {}

    def _diag(self, msg):
        for s in msg.status:
            if s.name == 'plant_sim':
                self.diag.append((s.level, s.message, {kv.key: kv.value for kv in s.values}))

    def _att(self, data):
        (sec, nanosec), q, _ = self.wire.read_imu(data)
        stamp = sec * 1_000_000_000 + nanosec
        if self.t0 is None or stamp < self.t0:
            return
        k = round((stamp - self.t0) * RATE_HZ / 1e9)
        self.flown.setdefault(k, self.itf.quaternion_to_euler(*q))
        names, efforts = self.command(k)
        msg = self.JointState(name=list(names), effort=[float(e) for e in efforts])
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        self.pub.publish(msg)

    def _call(self, client, request):
        assert client.wait_for_service(timeout_sec=30.0)
        future = client.call_async(request)
        assert spin_until(self.node, future.done, timeout=10.0)
        return future.result()

    def episode(self, command, steps=60):
        """Fly `steps` lockstep samples from a reset answering sample k with command(k)."""
        self._call(self.pause_client, self.SetBool.Request(data=True))
        self.t0 = None
        message = self._call(self.reset_client, self.Trigger.Request()).message
        self.t0 = int(message.split('next sample stamp ')[1].split()[0])
        self.command, self.flown = command, {}
        self._call(self.pause_client, self.SetBool.Request(data=False))
        assert spin_until(self.node, lambda: len(self.flown) > steps, timeout=60.0), \
            f'lockstep stopped after {len(self.flown)} samples'
        self._call(self.pause_client, self.SetBool.Request(data=True))
        return np.array([self.flown[k] for k in range(steps)])


def _const(names, efforts):
    return lambda k: (names, efforts)


def test_lockstep_takes_esc_command_by_name_and_a_nan_is_a_latched_fault(
        start_node, rclpy_node):
    # Before: plant_sim read the efforts by position, so [esc4, esc3, esc2, esc1] drove motor
    # 1 with the first effort, and a NaN went into the stand model.
    driver = Driver(rclpy_node)
    plant = _plant(start_node, 'lockstep')
    one = driver.episode(_const(NAMES, (1600.0, 1000.0, 1000.0, 1000.0)))
    four = driver.episode(_const(NAMES, (1000.0, 1000.0, 1000.0, 1600.0)))
    # [esc4, esc3, esc2, esc1] with the 1600 us first: motor 4 (by position it was motor 1).
    permuted = driver.episode(_const(NAMES[::-1], (1600.0, 1000.0, 1000.0, 1000.0)))
    assert np.abs(one[-1] - four[-1]).max() > 1e-3, 'motor 1 and motor 4 fly the same'
    assert np.array_equal(permuted, four), 'permuted names did not drive the named motors'
    assert np.array_equal(driver.episode(_const(('esc2', 'esc4', 'esc1', 'esc3'),
                                                (1000.0, 1000.0, 1600.0, 1000.0))), one)
    # Not counted: a stall before any step (the plant's first sample came before the probe's
    # first pause and the probe ignores samples before its reset: start-up under load, clean
    # clone cc29, 2026-12-21). Names and faults are what this test is about.
    assert not [d for d in driver.diag if d[0] != b'\x00' and d[0] != 0
                and not ('stalled' in d[1] and d[2].get('steps') == '0')], driver.diag
    # A NaN at step 20 is a fault: the stand steps on with the stop pulse (esc.min_us) for
    # that and every later step, however good the commands are again, until ~/reset.
    bad = (1600.0, math.nan, 1000.0, 1000.0)
    n_diag = len(driver.diag)
    t_bad = time.monotonic()
    nan = driver.episode(lambda k: (NAMES, bad if k == 20 else (1600.0, 1000.0, 1000.0, 1000.0)))
    stopped = driver.episode(lambda k: (NAMES, (1000.0,) * 4 if k >= 20
                                        else (1600.0, 1000.0, 1000.0, 1000.0)))
    assert np.isfinite(nan).all()
    assert np.array_equal(nan, stopped), 'after the NaN the motors were not at the stop pulse'
    assert spin_until(rclpy_node, lambda: any(d[0] in (2, b'\x02') for d in driver.diag[n_diag:]),
                      timeout=3.0), driver.diag[-1:]
    level, message, values = next(d for d in driver.diag[n_diag:] if d[0] in (2, b'\x02'))
    assert '/esc_command fault' in message and 'esc2 = nan is not finite' in message, message
    assert values['esc_command_fault'] == 'esc2 = nan is not finite', values
    assert int(values['esc_command_faults']) >= 1, values
    print(f'lockstep NaN: ERROR /diagnostics {time.monotonic() - t_bad:.2f} s after the '
          'episode started (two episodes flown)')
    # ~/reset ended the latch: the same good episode flies as before.
    assert np.array_equal(driver.episode(_const(NAMES, (1600.0, 1000.0, 1000.0, 1000.0))), one)
    assert 'The simulated motors are at the stop pulse' in plant.log()
    assert plant.alive()


@pytest.mark.serial
def test_realtime_a_duplicate_name_is_a_fault_reported_at_once(start_node, rclpy_node):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    seen = []
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: seen.extend(
        (time.monotonic(), s) for s in m.status if s.name == 'plant_sim'), 10)
    pub = rclpy_node.create_publisher(JointState, '/esc_command', QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE))
    plant = _plant(start_node, 'realtime')
    assert spin_until(rclpy_node, lambda: len(seen) >= 1, timeout=30.0), plant.log()
    assert seen[-1][1].level in (0, b'\x00')
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0, timeout=10.0)
    t_bad = time.monotonic()
    pub.publish(JointState(name=['esc1', 'esc1', 'esc3', 'esc4'], effort=[1200.0] * 4))
    assert spin_until(rclpy_node, lambda: any(s.level in (2, b'\x02') for t, s in seen),
                      timeout=2.0), [s.message for _, s in seen]
    t, status = next((t, s) for t, s in seen if s.level in (2, b'\x02'))
    assert 'esc1 given twice' in status.message, status.message
    print(f'realtime duplicate name: ERROR /diagnostics after {(t - t_bad) * 1e3:.0f} ms')
    assert t - t_bad < 0.5
    assert plant.alive()
