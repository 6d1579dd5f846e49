"""
Before propellers spin, over a real pty: virtual_arduino + serial_bridge + a probe (issue 16).

The bridge's set-up services (std_srvs only, arguments as parameters) against the virtual
Arduino, which follows the firmware's rules (firmware_logic.py; the compiled firmware is
checked in simavr by test_simavr_safety.py): the motor test finds the wiring faults the
virtual board injects, the ESC calibration runs its pulse sequence and refuses without the
propellers-off flag, the IMU calibration is stored, the kill input latches, and /esc_applied
shows what the board applied (the spin-up ramp after arming).
"""
import os

import pytest

from conftest import PYTHON, spin_until
from test_serial_bridge import CONTROLLER, Graph

# Serial (test/conftest.py, docs/testing.md), except the IMU calibration (services answered,
# nothing armed): the motor tests and the ESC calibration stop on the bridge's 100 ms
# fail-safes ("telemetry older than 100 ms" beside 3 other workers on 2 cores in a
# clean-clone run, 2026-12-20).


class SetupGraph(Graph):
    """Graph plus /esc_applied and the bridge's set-up services."""

    def __init__(self, node, tmp_path):
        super().__init__(node, tmp_path)
        from sensor_msgs.msg import JointState
        self.applied = []
        node.create_subscription(JointState, '/esc_applied', self.applied.append, 50)

    def call(self, name, srv='Trigger', timeout=30.0, **fields):
        from std_srvs.srv import SetBool, Trigger
        kind = {'Trigger': Trigger, 'SetBool': SetBool}[srv]
        client = self.node.create_client(kind, f'/serial_bridge/{name}')
        assert client.wait_for_service(timeout_sec=10.0), name
        future = client.call_async(kind.Request(**fields))
        assert spin_until(self.node, future.done, timeout=timeout), f'{name} did not answer'
        return future.result()

    def applied_since(self, n):
        return [(list(m.effort[:4]), dict(zip(m.name[4:], m.effort[4:])))
                for m in self.applied[n:]]


def _start(start_node, start_process, graph, *board_args, params=()):
    board = start_process(PYTHON, '-m', 'quad_serial_bridge.virtual_arduino', '--link',
                          graph.link, '--control', graph.control, '--events',
                          str(graph.events), *board_args)
    assert spin_until(graph.node, lambda: os.path.exists(graph.link), timeout=30.0), board.log()
    args = ['-p', f'port:={graph.link}']
    for p in params:
        args += ['-p', p]
    bridge = start_node('quad_serial_bridge', 'serial_bridge', '--ros-args', *args)
    assert spin_until(graph.node, lambda: len(graph.attitude) > 10, timeout=20.0), bridge.log()
    graph.assert_alone({'serial_bridge'})
    return board, bridge


@pytest.fixture
def graph(rclpy_node, tmp_path):
    return SetupGraph(rclpy_node, tmp_path)


# The fault cases test the motors the fault is in (motor_test.motors): each motor takes 3-4 s
# (its settle, 0.3 s of baseline, 1.5 s of spin), and the healthy case tests all four.
@pytest.mark.serial
@pytest.mark.parametrize('fault, motors, expect', [
    ((), '[1,2,3,4]', 'motor 1: ok; motor 2: ok; motor 3: ok; motor 4: ok'),
    (('--swap-motors', '2,3'), '[2,3]', 'motors 2 and 3 are swapped'),
    (('--reverse-motor', '4'), '[4]', 'motor 4 spins the wrong way'),
])
def test_motor_test_finds_the_wiring_faults(graph, start_node, start_process, fault, motors,
                                            expect):
    _start(start_node, start_process, graph, *fault, params=(f'motor_test.motors:={motors}',))
    n = len(graph.applied)
    result = graph.call('motor_test', timeout=60.0)
    print(f'motor test {fault}: {result.message}')
    assert result.success == (not fault) and expect in result.message, result.message
    # One motor at a time, capped at the test pulse, under the ramp; the board disarmed after.
    spun = graph.applied_since(n)
    assert any(max(esc) > 1150 for esc, _ in spun)
    assert all(sum(u > 1000 for u in esc) <= 1 and max(esc) <= 1200 for esc, _ in spun)
    assert graph.diagnostics()['armed'] == 'False'


@pytest.mark.serial
def test_esc_calibration_sequence_through_the_services(graph, start_node, start_process):
    _start(start_node, start_process, graph, params=('motor_test.motors:=[1]',))
    refused = graph.call('esc_calibration/start', 'SetBool', data=False)
    assert not refused.success and 'propeller' in refused.message
    n = len(graph.applied)
    started = graph.call('esc_calibration/start', 'SetBool', data=True)
    assert started.success, started.message
    assert spin_until(graph.node, lambda: any(f['esc_cal'] and esc == [2000.0] * 4
                                              for esc, f in graph.applied_since(n)), 3.0)
    graph.spin(1.0)
    high = graph.applied_since(n)
    assert all(not f['armed'] for _, f in high)
    done = graph.call('esc_calibration/confirm', timeout=15.0)
    assert done.success, done.message
    graph.spin(0.3)
    tail = graph.applied_since(len(graph.applied) - 5)
    assert all(esc == [1000.0] * 4 and not f['esc_cal'] for esc, f in tail)
    # Once armed (here: a motor test of one motor), the boot window of the calibration is
    # closed.
    tested = graph.call('motor_test', timeout=60.0)
    assert tested.success and tested.message == 'motor 1: ok', tested.message
    late = graph.call('esc_calibration/start', 'SetBool', data=True)
    assert not late.success and 'armed' in late.message, late.message


def test_imu_calibration_is_stored_and_read_back(graph, start_node, start_process, tmp_path):
    eeprom = tmp_path / 'eeprom.bin'
    _start(start_node, start_process, graph, '--eeprom', str(eeprom))
    before = graph.call('imu/read')
    assert before.success and 'nothing stored' in before.message
    gyro = graph.call('imu/calibrate_gyro')
    level = graph.call('imu/calibrate_level')
    assert gyro.success and level.success, (gyro.message, level.message)
    after = graph.call('imu/read')
    assert 'stored (version 1, CRC ok)' in after.message and 'calibrated' in after.message
    from quad_serial_bridge import calibration as C
    assert C.unpack(eeprom.read_bytes())[0] == C.OK
    assert graph.diagnostics()['imu_calibration_stored'] == 'True'


@pytest.mark.serial
def test_kill_latches_and_esc_applied_shows_the_ramp(graph, start_node, start_process,
                                                     tmp_path):
    _start(start_node, start_process, graph)
    script = tmp_path / 'pd_controller.py'
    script.write_text(CONTROLLER)
    start_process(PYTHON, str(script))
    graph.wait_controller()
    n = len(graph.applied)
    armed = graph.arm_when_fresh()
    assert armed.success, armed.message

    def armed_esc():
        return [e for e, f in graph.applied_since(n) if f['armed']]
    # The PD controller asks ~1400 us at once; the board's ramp (1 s to 2000 us) brings the
    # pins up over ~0.4 s: the first armed frames are far below, later ones at the command.
    spin_until(graph.node, lambda: len(armed_esc()) > 15 and max(armed_esc()[-1]) > 1300,
               timeout=5.0)
    esc = armed_esc()
    assert esc and max(esc[0]) < 1100 and max(esc[-1]) > 1300
    assert sorted(max(e) for e in esc[:15]) == [max(e) for e in esc[:15]]
    graph.fault('kill')
    graph.spin(1.0)                 # the kill latches: still stopped a second later
    tail = graph.applied_since(len(graph.applied) - 10)
    assert all(f['killed'] and not f['armed'] and e == [1000.0] * 4 for e, f in tail)
    again = graph.arm(True)
    assert not again.success and 'kill' in again.message, again.message
    diag = graph.diagnostics()
    assert diag['kill_latched'] == 'True' and 'kill' in diag['disarm_reason']


@pytest.mark.serial
def test_setup_parameters_apply_live_or_are_refused_with_the_reason(graph, start_node,
                                                                    start_process, tmp_path):
    # Merge of issues 15 and 16: a limit change rebuilds the link's limits and must keep the
    # battery floor; the board refuses a new ramp or mounting while armed, so the bridge
    # refuses those changes then (issue 15 item 1: applied at once or refused, with a reason).
    from test_serial_safety import _set
    _start(start_node, start_process, graph, '--vbat-mv', '14000',
           params=('battery_min_v:=15.0',))
    script = tmp_path / 'pd_controller.py'
    script.write_text(CONTROLLER)
    start_process(PYTHON, str(script))
    graph.wait_controller()
    graph.spin(0.5)
    low = graph.arm_when_fresh()
    assert not low.success and 'battery 14.00 V is below' in low.message, low.message
    assert _set(graph.node, 'esc_max_us', 1900.0).successful
    still = graph.arm_when_fresh()
    assert not still.success and 'battery 14.00 V is below' in still.message, still.message
    assert _set(graph.node, 'battery_min_v', 13.0).successful
    graph.spin(0.5)                             # the new floor reaches the board too
    armed = graph.arm_when_fresh()
    assert armed.success, armed.message
    for name, value in (('spinup_ramp_s', 0.5), ('imu_orientation', 1)):
        result = _set(graph.node, name, value)
        assert not result.successful and name in result.reason and 'armed' in result.reason, \
            (name, result.reason)
    assert graph.arm(False).success
    assert _set(graph.node, 'spinup_ramp_s', 0.5).successful
    ramp = None
    for _ in range(5):
        ramp = graph.diagnostics().get('spinup_ramp_ms')
        if ramp == '500':
            break
    assert ramp == '500', ramp


@pytest.mark.serial
def test_the_controller_mixes_with_the_measured_battery(graph, start_node, start_process):
    # Issue 16 item 4: the board's battery sense reaches the controller's mixer. The virtual
    # board measures 14.5 V: the controller flies with it (supply_v is the law's own value),
    # and falls back to battery_v, warning, once the readings stop (the bridge is gone).
    from test_serial_safety import _set
    _, bridge = _start(start_node, start_process, graph, '--vbat-mv', '14500',
                       params=('battery_min_v:=13.0',))
    controller = start_node('quad_attitude_control', 'controller')

    def supply(source):
        found = [{kv.key: kv.value for kv in s.values} for m in graph.diag for s in m.status
                 if s.name == 'attitude_controller']
        return next((d for d in reversed(found) if source in d['supply_source']), None)

    assert spin_until(graph.node, lambda: supply('measured'), timeout=90.0), controller.log()
    assert float(supply('measured')['supply_v']) == pytest.approx(14.5, abs=0.01)
    refused = _set(graph.node, 'battery_source', 'adc', '/attitude_controller')
    assert not refused.successful and 'one of measured, fixed' in refused.reason
    assert _set(graph.node, 'battery_source', 'fixed', '/attitude_controller').successful
    assert spin_until(graph.node, lambda: supply('fixed'), timeout=10.0), controller.log()
    assert float(supply('fixed')['supply_v']) == 16.8
    assert _set(graph.node, 'battery_source', 'measured',
                '/attitude_controller').successful
    graph.diag.clear()
    assert spin_until(graph.node, lambda: supply('measured'), timeout=10.0), controller.log()
    bridge.stop()
    assert spin_until(graph.node, lambda: supply('old'), timeout=20.0), controller.log()
    assert float(supply('old')['supply_v']) == 16.8
    assert 'mixer supply voltage 14.50 V: measured' in controller.log()
