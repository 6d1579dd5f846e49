"""
The command path of serial_bridge over a real pty (issue 23 items 6, 7 and 11).

Real processes on an isolated ROS domain (conftest): the virtual Arduino (firmware_logic's
rules), serial_bridge, and this probe as the controller (it publishes /esc_command itself, so it
knows what it sent). What the board got and when comes from the virtual Arduino's event log
(time.monotonic(), the probe's clock too).
- item 6: ~/arm waits for a slow board's confirmation without blocking the executor;
- item 7: /esc_command by joint name; a value that is no pulse or a malformed message stops
  every motor at once, latched, reported in /diagnostics (ERROR, reason, count);
- item 11: armed, a battery below battery_min_v warns at once and lands the stand (ramp-down,
  then disarm) after battery_land_grace_s.
"""
import math
import time

from conftest import spin_until
import pytest
from test_serial_bridge import Graph
from test_serial_safety import _set, _start

# The whole module runs in the serial pass (test/conftest.py, docs/testing.md): its nodes run
# on the wall clock (the bridge's 100 ms fail-safes, real-time playback or discovery), and
# beside 3 other workers on 2 cores they failed in a clean-clone run (2026-12-20).
pytestmark = pytest.mark.serial


class Probe:
    """The probe as the controller: `names` and `efforts` published at 50 Hz."""

    def __init__(self, node, efforts=(1000.0,) * 4, names=('esc1', 'esc2', 'esc3', 'esc4')):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        self.JointState = JointState
        self.names, self.efforts = list(names), list(efforts)
        self.pub = node.create_publisher(JointState, '/esc_command', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE))
        node.create_timer(0.02, self.publish)

    def publish(self):
        self.pub.publish(self.JointState(name=self.names, effort=[float(e) for e in
                                                                  self.efforts]))

    def send(self, names, efforts):
        """From now on publish these (returns the monotonic time just before the change)."""
        t = time.monotonic()
        self.names, self.efforts = list(names), list(efforts)
        return t


@pytest.fixture
def graph(rclpy_node, tmp_path):
    return Graph(rclpy_node, tmp_path)


def _bridge_status(graph, n=0):
    """Return the serial_bridge DiagnosticStatus messages received since index n."""
    return [s for m in graph.diag[n:] for s in m.status if s.name == 'serial_bridge: link']


# ---- item 6 ------------------------------------------------------------------------------
def test_arming_a_slow_board_waits_without_blocking_the_command_path(
        graph, start_node, start_process):
    # Before: ~/arm slept in the executor, so /esc_command was not processed while it waited
    # and a board confirming after >= 0.1 s was refused at 81-98 ms with "/esc_command older
    # than 100 ms" whatever arm_timeout_s said.
    _start(start_node, start_process, graph)
    assert _set(graph.node, 'arm_timeout_s', 2.0).successful
    Probe(graph.node)
    graph.spin(0.5)
    graph.fault('arm_delay 0.3')
    graph.spin(0.1)
    t0 = time.monotonic()
    armed = graph.arm_when_fresh()
    took = time.monotonic() - t0
    assert armed.success and armed.message == 'armed', armed.message
    assert took >= 0.3, took
    print(f'a board confirming 0.3 s after the edge: armed after {took * 1e3:.0f} ms')
    d = graph.diagnostics()
    assert d['armed'] == 'True', d
    assert graph.arm(False).success
    # A board slower than arm_timeout_s: refused with that reason, and the board never armed.
    assert _set(graph.node, 'arm_timeout_s', 0.5).successful
    graph.fault('arm_delay 3.0')
    graph.spin(0.3)
    n_events = len(graph.read_events())
    refused = graph.arm_when_fresh()
    assert not refused.success, refused.message
    assert 'did not confirm the arming within 0.50 s' in refused.message, refused.message
    graph.spin(3.5)
    later = graph.read_events()[n_events:]
    assert not [e for e in later if e['event'] == 'outputs' and e['armed']]


# ---- item 7 ------------------------------------------------------------------------------
def _commands(events, t0, armed=None):
    return [e for e in events if e['event'] == 'command' and e['t'] > t0
            and (armed is None or e['arm'] == armed)]


def test_esc_command_is_taken_by_name(graph, start_node, start_process):
    # Before: names were ignored, so [esc4, esc3, esc2, esc1] drove ESC1 with the first effort.
    _start(start_node, start_process, graph)
    probe = Probe(graph.node, names=('esc4', 'esc3', 'esc2', 'esc1'),
                  efforts=(1400.0, 1300.0, 1200.0, 1100.0))
    graph.spin(0.5)
    armed = graph.arm_when_fresh()
    assert armed.success, armed.message
    t = time.monotonic()
    graph.spin(0.5)
    flown = _commands(graph.read_events(), t, armed=True)
    assert len(flown) >= 10 and all(e['esc_us'] == [1100, 1200, 1300, 1400] for e in flown), \
        flown[:3]
    assert probe.names[0] == 'esc4'


BAD = [
    ('NaN', ('esc1', 'esc2', 'esc3', 'esc4'), (1400.0, math.nan, 1400.0, 1400.0), 'not finite'),
    ('1e30', ('esc1', 'esc2', 'esc3', 'esc4'), (1400.0, 1400.0, 1e30, 1400.0), 'outside'),
    ('65536.7', ('esc1', 'esc2', 'esc3', 'esc4'), (65536.7, 1400.0, 1400.0, 1400.0), 'outside'),
    ('duplicate name', ('esc1', 'esc1', 'esc3', 'esc4'), (1400.0,) * 4, 'given twice'),
    ('unknown name', ('esc1', 'esc2', 'esc3', 'motor4'), (1400.0,) * 4, 'unknown joint'),
    ('three efforts', ('esc1', 'esc2', 'esc3'), (1400.0,) * 3, 'needs 4 names'),
]


@pytest.mark.serial
def test_a_bad_esc_command_stops_every_motor_at_once_latched_and_reported(
        graph, start_node, start_process):
    # Before: 1e30 and 65536.7 became 2000 us, NaN stopped only that motor, a wrong count was
    # ignored with a warning (the motors kept the last command until the 100 ms timeout).
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    board, bridge = _start(start_node, start_process, graph)
    good = (('esc1', 'esc2', 'esc3', 'esc4'), (1400.0,) * 4)
    probe = Probe(graph.node, efforts=good[1])
    seen = []                                   # (arrival time, serial_bridge status)

    def on_diag(msg):
        seen.extend((time.monotonic(), st) for st in msg.status
                    if st.name == 'serial_bridge: link')
    graph.node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    graph.spin(0.5)
    delays, last_count = [], 0
    for label, names, efforts, words in BAD:
        probe.send(*good)
        graph.spin(0.3)
        armed = graph.arm_when_fresh()
        assert armed.success, (label, armed.message)
        graph.spin(0.3)
        n_seen = len(seen)
        t_bad = probe.send(names, efforts)
        graph.spin(0.5)
        events = graph.read_events()
        # THEN the command frame that follows the bad one is the stop pulse with the arm
        # flag 0 (before it at most the good command that was on its way) ...
        after = _commands(events, t_bad)
        i_stop = next(i for i, e in enumerate(after) if not e['arm'])
        assert i_stop <= 2 and after[i_stop]['esc_us'] == [1000] * 4, (label, after[:3])
        assert all(e['esc_us'] == [1400] * 4 for e in after[:i_stop]), (label, after[:3])
        stop = next(e for e in events if e['t'] > t_bad and e['event'] == 'outputs')
        assert not stop['armed'] and stop['esc_us'] == [1000] * 4, (label, stop)
        delays.append((stop['t'] - t_bad) * 1e3)
        # ... no armed command follows, even when the commands are good again (latched) ...
        t_good = probe.send(*good)
        graph.spin(0.4)
        assert not _commands(graph.read_events(), after[i_stop]['t'], armed=True), label
        # ... and /diagnostics said ERROR with the reason at once (not at the next 1 Hz one).
        t_diag, first = next(((t, st) for t, st in seen[n_seen:]
                              if st.level == DiagnosticStatus.ERROR), (None, None))
        assert first is not None, label
        values = {kv.key: kv.value for kv in first.values}
        assert '/esc_command fault' in first.message, first.message
        assert words in values['esc_command_fault'], (label, values['esc_command_fault'])
        assert int(values['esc_command_faults']) > last_count, (label, values)
        last_count = int(values['esc_command_faults'])
        assert words in values['disarm_reason'] and values['armed'] == 'False'
        assert t_diag - t_bad < 0.3, (label, t_diag - t_bad)
        assert t_good > t_bad
    print('bad /esc_command -> stop pulse at the board after (ms): '
          + ', '.join(f'{b[0]} {d:.1f}' for b, d in zip(BAD, delays)))
    assert max(delays) <= 100.0, delays
    # Re-arming clears the fault from the diagnostics.
    assert graph.arm_when_fresh().success
    graph.spin(0.3)
    d = graph.diagnostics()
    assert d['esc_command_fault'] == 'none' and d['armed'] == 'True', d
    assert 'All motors stopped' in bridge.log()
    assert board.alive() and bridge.alive()


# ---- item 11 -----------------------------------------------------------------------------
@pytest.mark.serial
def test_a_low_battery_in_flight_warns_at_once_then_lands_the_stand(
        graph, start_node, start_process):
    # Before: already armed, a battery below battery_min_v neither warned nor stopped.
    from quad_serial_bridge.link import LAND_RATE_US_S
    grace = 1.0
    board, bridge = _start(start_node, start_process, graph, '--vbat-mv', '15500')
    for name, value in (('battery_min_v', 14.0), ('battery_land_grace_s', grace)):
        assert _set(graph.node, name, value).successful
    Probe(graph.node, efforts=(1400.0, 1400.0, 1400.0, 1400.0))
    graph.spin(0.6)
    armed = graph.arm_when_fresh()
    assert armed.success, armed.message
    graph.spin(1.5)                             # past the board's spin-up ramp
    assert graph.diagnostics()['battery_failsafe'] == 'ok'
    n_diag = len(graph.diag)
    t_low = graph.fault('vbat 13000')

    def warned():
        return next((s for s in _bridge_status(graph, n_diag)
                     if any(kv.key == 'battery_failsafe' and kv.value.startswith('low')
                            for kv in s.values)), None)
    assert spin_until(graph.node, lambda: warned() is not None, timeout=1.0)
    t_warn = time.monotonic() - t_low
    assert 'battery below battery_min_v in flight' in warned().message
    graph.spin(grace + 1.5)
    events = graph.read_events()
    flown = _commands(events, t_low, armed=True)
    landed = next(e for e in events if e['t'] > t_low and e['event'] == 'outputs'
                  and not e['armed'])
    t_land = landed['t'] - t_low
    # Ramp-down: from 1400 us at LAND_RATE_US_S (0.8 s), after the grace period; the STATUS
    # that shows the low battery comes within 0.2 s (5 Hz) of the change.
    expect = grace + (1400 - 1000) / LAND_RATE_US_S
    print(f'low battery: warned {t_warn * 1e3:.0f} ms after the drop, stop pulse '
          f'{t_land:.2f} s after it (grace {grace} s + ramp {expect - grace:.1f} s)')
    assert t_warn <= 0.5
    assert 'landed' in graph.diagnostics()['disarm_reason'], bridge.log()[-3000:]
    assert expect <= t_land <= expect + 0.35, t_land
    ramp = [e for e in flown if e['t'] > t_low + grace + 0.25]
    peaks = [max(e['esc_us']) for e in ramp]
    assert len(ramp) >= 10 and peaks == sorted(peaks, reverse=True) and peaks[0] < 1400, peaks
    assert all(max(e['esc_us']) == 1400 for e in flown if e['t'] < t_low + grace), \
        'the grace period flew the commands as sent'
    d = graph.diagnostics()
    assert d['armed'] == 'False' and 'landed' in d['disarm_reason'], d
    log = bridge.log()
    assert 'below battery_min_v 14.00 V in flight' in log and 'landing' in log
    refused = graph.arm(True)
    assert not refused.success and 'below battery_min_v' in refused.message, refused.message
    assert board.alive() and bridge.alive()
