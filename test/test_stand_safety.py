"""
Issue 23 over a real pty: the motor test, the ESC calibration, requests and board settings.

virtual_arduino (the firmware's rules, firmware_logic.py) + serial_bridge + this probe, as in
test_stand_setup.py. What the board did and when comes from its event log (time.monotonic(),
the board's timeline): `command` / `outputs` (pulses commanded), `mode` (ESC calibration
entered or left, with the pins), `request` / `request_lost`; /esc_applied shows the pins.
The firmware's own rules for the same items run on the compiled firmware in simavr
(src/quad_serial_bridge/test/test_simavr_safety.py).
"""
import os
import subprocess
import sys
import time

import pytest

from conftest import PYTHON, spin_until
from test_serial_bridge import _first, _wait_drop_and_stop, CONTROLLER
from test_serial_safety import _set
from test_stand_setup import _start, SetupGraph

# Serial (test/conftest.py, docs/testing.md), except the limit refusals (a parameter refused
# at once, nothing armed or requested): the bridge's 100 ms fail-safes and the 3 s request
# timeouts run on the wall clock, and beside 3 other workers on 2 cores the stand tests
# failed in a clean-clone run (2026-12-20).


@pytest.fixture
def graph(rclpy_node, tmp_path):
    return SetupGraph(rclpy_node, tmp_path)


def _call_async(graph, name, srv='Trigger', **fields):
    from std_srvs.srv import SetBool, Trigger
    kind = {'Trigger': Trigger, 'SetBool': SetBool}[srv]
    client = graph.node.create_client(kind, f'/serial_bridge/{name}')
    assert client.wait_for_service(timeout_sec=10.0), name
    return client.call_async(kind.Request(**fields))


def _controller(start_process, graph, tmp_path):
    script = tmp_path / 'pd_controller.py'
    script.write_text(CONTROLLER)
    start_process(PYTHON, str(script))
    graph.wait_controller()


# ---- item 1: the motor test's pulses --------------------------------------------------------
@pytest.mark.serial
def test_motor_test_spins_one_motor_at_its_pulse_whatever_esc_min_us(
        graph, start_node, start_process):
    # esc_min_us 1500 used to clamp every "stop" pulse (and the 1200 us test pulse) to 1500 us.
    _start(start_node, start_process, graph,
           params=('esc_min_us:=1500.0', 'motor_test.motors:=[1, 4]'))
    n = len(graph.applied)
    result = graph.call('motor_test', timeout=60.0)
    assert result.success, result.message
    spun = [esc for esc, f in graph.applied_since(n) if f['armed']]
    assert spun and all(sum(u > 1000 for u in esc) <= 1 and max(esc) <= 1200 for esc in spun)
    assert any(esc[0] > 1150 for esc in spun) and any(esc[3] > 1150 for esc in spun)
    assert not any(esc[1] > 1000 or esc[2] > 1000 for esc in spun)


# ---- item 2: the motor test stops within 100 ms of a telemetry loss -------------------------
def _spinning(graph, t0):
    return next((e for e in graph.read_events() if e['t'] > t0 and e['event'] == 'command'
                 and e['arm'] and max(e['esc_us']) > 1000), None)


@pytest.mark.serial
def test_motor_test_stops_within_100_ms_of_a_telemetry_loss(graph, start_node, start_process):
    """
    The board drops its telemetry (it still takes commands) while a motor spins in the test.

    The stop command reaches the board within 100 ms of the last telemetry frame it sent whole
    (the board's timeline), written by the bridge (not the board's own watchdog), and before
    the service's reply. Two busy processes beside it; run 4 times.
    """
    _start(start_node, start_process, graph, params=('motor_test.motors:=[1]',
                                                     'motor_test.duration_s:=3.0'))
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(2)]
    latencies = []
    try:
        for _ in range(4):
            t0 = time.monotonic()
            future = _call_async(graph, 'motor_test')
            assert spin_until(graph.node, lambda: future.done() or _spinning(graph, t0),
                              timeout=20.0)
            assert not future.done(), future.result().message
            graph.spin(0.2)
            t_fault = graph.fault('drop 25')
            assert spin_until(graph.node, future.done, timeout=20.0)
            t_reply = time.monotonic()
            result = future.result()
            assert not result.success and 'telemetry' in result.message, result.message
            fault, stop = _wait_drop_and_stop(graph, t_fault)
            assert stop is not None and stop['event'] == 'outputs', stop
            assert stop['t'] <= t_reply
            latencies.append((stop['t'] - fault['last_telemetry_t']) * 1e3)
            print(f'motor test stop {latencies[-1]:.1f} ms after the last good frame; '
                  f'load {os.getloadavg()[0]:.2f}')
            graph.spin(0.8)
            assert graph.call('reset').success      # the stand back level (SIM_RESET)
            graph.spin(0.5)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert max(latencies) <= 100.0, latencies


# ---- item 3: a controller publishing during the test ----------------------------------------
@pytest.mark.serial
def test_motor_test_while_a_controller_publishes_keeps_the_port(
        graph, start_node, start_process, tmp_path):
    # /esc_command during a test has no frame to send: that used to count as a failed write
    # ("port lost"), which reopened the port (an Uno resets).
    _start(start_node, start_process, graph, params=('motor_test.motors:=[2]',))
    _controller(start_process, graph, tmp_path)
    result = graph.call('motor_test', timeout=60.0)
    assert result.success, result.message
    d = graph.diagnostics()
    assert d['reconnects'] == '0' and d['armed'] == 'False', d


# ---- item 4: telemetry loss ends an ESC calibration -----------------------------------------
@pytest.mark.serial
def test_telemetry_loss_aborts_the_esc_calibration(graph, start_node, start_process):
    _start(start_node, start_process, graph)
    started = graph.call('esc_calibration/start', 'SetBool', data=True)
    assert started.success, started.message
    assert spin_until(graph.node, lambda: any(esc == [2000.0] * 4 for esc, _ in
                                              graph.applied_since(len(graph.applied) - 3)), 3.0)
    t_fault = graph.fault('drop 25')
    graph.spin(1.2)                         # the 25 frames (0.5 s), then telemetry again
    events = graph.read_events()
    fault = _first(events, t_fault, lambda e: e['event'] == 'fault' and e['kind'] == 'drop')
    ended = _first(events, fault['last_telemetry_t'], lambda e: e['event'] == 'mode')
    assert ended is not None and ended['mode'] == 'flight' and ended['esc_us'] == [1000] * 4
    ms = (ended['t'] - fault['last_telemetry_t']) * 1e3
    print(f'ESC calibration ended {ms:.1f} ms after the last good frame ({ended["cause"]})')
    assert ms <= 100.0
    tail = graph.applied_since(len(graph.applied) - 5)
    assert tail and all(esc == [1000.0] * 4 and not f['esc_cal'] for esc, f in tail)
    assert 'telemetry' in graph.diagnostics()['esc_calibration_aborted']


# ---- item 5: every request its own reply ----------------------------------------------------
@pytest.mark.serial
def test_concurrent_requests_each_get_their_own_reply(graph, start_node, start_process):
    # Replies used to be read from the newest STATUS only: two requests at once, and one of
    # them "did not answer" while the board ran it (here: 2000 us on every output).
    _start(start_node, start_process, graph)
    start = _call_async(graph, 'esc_calibration/start', 'SetBool', data=True)
    read = _call_async(graph, 'imu/read')
    assert spin_until(graph.node, lambda: start.done() and read.done(), timeout=10.0)
    assert start.result().success, start.result().message
    assert read.result().success and 'orientation' in read.result().message, read.result()
    aborted = graph.call('esc_calibration/abort')
    assert aborted.success, aborted.message


@pytest.mark.serial
def test_a_lost_request_is_sent_again_and_answered(graph, start_node, start_process):
    _start(start_node, start_process, graph)
    graph.spin(0.5)
    graph.fault('droprequest 1')
    graph.spin(0.2)
    started = graph.call('esc_calibration/start', 'SetBool', data=True)
    assert started.success, started.message
    lost = [e for e in graph.read_events() if e['event'] == 'request_lost']
    ran = [e for e in graph.read_events() if e['event'] == 'request' and e['code'] == 1]
    assert len(lost) == 1 and len(ran) == 1 and ran[0]['req_id'] == lost[0]['req_id']
    assert graph.call('esc_calibration/abort').success


@pytest.mark.serial
def test_an_unanswered_esc_calibration_start_leaves_the_board_at_the_stop_pulse(
        graph, start_node, start_process):
    # The board runs the start but every STATUS is lost: the bridge must not leave it at the
    # maximum pulse while it tells the user the board did not answer.
    _start(start_node, start_process, graph)
    graph.spin(0.5)
    graph.fault('mutestatus 100000')
    graph.spin(0.2)
    started = graph.call('esc_calibration/start', 'SetBool', data=True)
    assert not started.success and 'did not answer' in started.message, started.message
    assert 'abort sent' in started.message, started.message
    graph.spin(0.5)
    tail = graph.applied_since(len(graph.applied) - 5)
    assert tail and all(esc == [1000.0] * 4 and not f['esc_cal'] for esc, f in tail), tail


# ---- item 8: what the user reads is what the board applies ----------------------------------
@pytest.mark.serial
def test_a_setting_whose_request_was_lost_is_sent_again(graph, start_node, start_process):
    _start(start_node, start_process, graph)
    graph.spin(0.5)
    graph.fault('droprequest 1')
    graph.spin(0.2)
    assert _set(graph.node, 'spinup_ramp_s', 2.5).successful
    ramp = None
    for _ in range(4):
        ramp = graph.diagnostics().get('spinup_ramp_ms')
        if ramp == '2500':
            break
    assert ramp == '2500', ramp
    assert [e for e in graph.read_events() if e['event'] == 'request_lost']


@pytest.mark.serial
def test_arming_is_refused_while_the_board_has_not_confirmed_the_battery_floor(
        graph, start_node, start_process, tmp_path):
    # A board that never answers a request: battery_min_v is accepted but never applied.
    from test_serial_bridge import _start_board
    board = _start_board(start_process, graph)
    assert spin_until(graph.node, lambda: os.path.exists(graph.link), timeout=30.0), board.log()
    graph.fault('droprequest 100000')
    bridge = start_node('quad_serial_bridge', 'serial_bridge', '--ros-args', '-p',
                        f'port:={graph.link}', '-p', 'battery_min_v:=13.0')
    assert spin_until(graph.node, lambda: len(graph.attitude) > 10, timeout=20.0), bridge.log()
    _controller(start_process, graph, tmp_path)
    graph.spin(0.5)
    refused = graph.arm_when_fresh()
    assert not refused.success and 'not confirmed battery_min_v 13' in refused.message, \
        refused.message
    d = graph.diagnostics()
    assert d['armed'] == 'False' and 'battery_min_v' in d['settings_unconfirmed'], d
    test = graph.call('motor_test', timeout=30.0)
    assert not test.success and 'battery_min_v' in test.message, test.message
    assert not [e for e in graph.read_events() if e['event'] == 'outputs' and e['armed']]


@pytest.mark.parametrize('name, value', [('esc_stop_us', 900.0), ('esc_min_us', 950.0),
                                         ('esc_max_us', 2100.0)])
def test_limits_the_board_cannot_output_are_refused(graph, start_node, start_process, name,
                                                    value):
    # The board outputs 1000-2000 us: 900 us used to be accepted and sent, 1000 us applied.
    _start(start_node, start_process, graph)
    result = _set(graph.node, name, value)
    assert not result.successful and name in result.reason, result.reason
