"""
An exception in serial_bridge's tick or serial thread stops the motors and the bridge goes on.

Issue 23 follow-up: the tick thread sends the stop frames (timeouts, keepalives, landing); an
exception once ended it (a logging call), leaving only the board's own watchdog. No input
reaches an exception there today (the parser and the decoder refuse what they cannot take),
so the fault is injected through the bridge's test hook QUAD_BRIDGE_FAULT_FILE (off unless
set): the file's text names the thread that raises once. Real processes (conftest): the
virtual Arduino on a pty, serial_bridge, this probe as the controller.
"""
import os
import time

from conftest import spin_until
import pytest
from test_command_safety import _commands, Probe
from test_serial_bridge import Graph
from test_serial_safety import _start


@pytest.fixture
def graph(rclpy_node, tmp_path):
    return Graph(rclpy_node, tmp_path)


@pytest.mark.serial
@pytest.mark.parametrize('thread', ['tick', 'serial'])
def test_an_exception_in_a_bridge_thread_stops_the_motors_and_the_bridge_goes_on(
        graph, start_node, start_process, tmp_path, thread):
    # Before: the exception ended the thread. The tick thread gone, no stop frame came from
    # the bridge (the board's watchdog stopped the motors) and ~/arm was never confirmed (no
    # arming edge); the serial thread gone, no telemetry and ~/arm refused.
    from diagnostic_msgs.msg import DiagnosticStatus
    hook = tmp_path / 'fault'
    env = dict(os.environ, QUAD_BRIDGE_FAULT_FILE=str(hook))
    board, bridge = _start(start_node, start_process, graph, env=env)
    Probe(graph.node, efforts=(1400.0,) * 4)
    graph.spin(0.5)
    armed = graph.arm_when_fresh()
    assert armed.success, armed.message
    graph.spin(0.5)
    n_diag = len(graph.diag)
    t_fault = time.monotonic()
    hook.write_text(thread)
    assert spin_until(graph.node, lambda: not hook.exists(), timeout=2.0), 'hook never fired'
    graph.spin(0.5)
    events = graph.read_events()
    # THEN the bridge's stop frame (stop pulse, arm flag 0) follows at once, before the
    # board's 100 ms watchdog, and no armed command after it.
    after = _commands(events, t_fault)
    stop = next((e for e in after if not e['arm']), None)
    assert stop is not None and stop['esc_us'] == [1000] * 4, after[:5]
    assert not [e for e in after if e['arm'] and e['t'] > stop['t']]
    took_ms = (stop['t'] - t_fault) * 1e3
    outputs = next(e for e in events if e['t'] > t_fault and e['event'] == 'outputs')
    assert not outputs['armed'] and outputs['esc_us'] == [1000] * 4, outputs
    # ... /diagnostics says ERROR with the reason, counted, and the log says it.
    status = next((s for m in graph.diag[n_diag:] for s in m.status
                   if s.name == 'serial_bridge: link' and s.level == DiagnosticStatus.ERROR),
                  None)
    assert status is not None, 'no ERROR /diagnostics after the fault'
    values = {kv.key: kv.value for kv in status.values}
    assert values['internal_faults'] == '1', values
    assert f'{thread} thread: RuntimeError' in values['internal_fault'], values
    assert 'internal fault' in status.message and values['armed'] == 'False', status.message
    assert 'internal fault' in values['disarm_reason'], values
    assert 'Internal fault in the ' + thread in bridge.log()
    # ... and the bridge keeps serving: telemetry flows, a later ~/arm flies the commands.
    n_att = len(graph.attitude)
    graph.spin(0.3)
    assert len(graph.attitude) > n_att + 5, 'no /attitude after the fault'
    rearmed = graph.arm_when_fresh()
    assert rearmed.success, rearmed.message
    t_rearm = time.monotonic()
    graph.spin(0.5)
    flown = _commands(graph.read_events(), t_rearm, armed=True)
    assert len(flown) >= 10 and all(e['esc_us'] == [1400] * 4 for e in flown), flown[:3]
    d = graph.diagnostics()
    assert d['internal_fault'] == 'none' and d['internal_faults'] == '1', d
    assert d['armed'] == 'True', d
    print(f'{thread} thread exception: the bridge stop frame {took_ms:.1f} ms after the '
          'hook was written; re-armed and flying again')
    assert took_ms <= 100.0, took_ms
    assert board.alive() and bridge.alive()
