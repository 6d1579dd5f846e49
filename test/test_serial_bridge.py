"""End to end over a real pty: virtual_arduino + serial_bridge + a controller, with faults.

Real processes on an isolated ROS domain (conftest). The controller is a small plain-rclpy
PD script (the project's controller node had no executable module when this was written);
the virtual Arduino's event log (time.monotonic() stamps, same clock as this process) shows
what the board's outputs did and when. Fail-safe delays are measured on the board's own
timeline (frames and faults when it read them, watchdog trips at the firmware's deadline), not
from this process's clock: on a loaded machine the board may read a fault request late.
"""
import json
import os
import textwrap
import time

import pytest

from conftest import PYTHON, spin_until

# The whole module runs in the serial pass (test/conftest.py, docs/testing.md): its nodes run
# on the wall clock (the bridge's 100 ms fail-safes, real-time playback or discovery), and
# beside 3 other workers on 2 cores they failed in a clean-clone run (2026-12-20).
pytestmark = pytest.mark.serial

CONTROLLER = textwrap.dedent('''
    """Plain-rclpy PD around hover: enough to hold the stand level through the bridge."""
    import math
    import rclpy
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import Imu, JointState

    def main():
        rclpy.init()
        node = rclpy.create_node('test_pd_controller')
        pub = node.create_publisher(JointState, '/esc_command', QoSProfile(depth=1))

        def on_attitude(msg):
            q = msg.orientation
            roll = math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y))
            pitch = math.asin(max(-1.0, min(1.0, 2 * (q.w * q.y - q.z * q.x))))
            ur = -200.0 * roll - 20.0 * msg.angular_velocity.x
            up = -200.0 * pitch - 20.0 * msg.angular_velocity.y
            out = JointState()
            out.header.stamp = msg.header.stamp
            out.name = ['esc1', 'esc2', 'esc3', 'esc4']
            # '+' mixer of Eqs. (4)-(5): roll from esc4 - esc2, pitch from esc3 - esc1.
            out.effort = [1400.0 - up, 1400.0 - ur, 1400.0 + up, 1400.0 + ur]
            pub.publish(out)

        node.create_subscription(Imu, '/attitude', on_attitude, qos_profile_sensor_data)
        try:
            rclpy.spin(node)
        except KeyboardInterrupt:
            pass

    main()
''')


class Graph:
    """The probe's view: /attitude, /diagnostics, ~/arm, and the virtual Arduino's events."""

    def __init__(self, node, tmp_path):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import qos_profile_sensor_data
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import Imu, JointState
        from std_srvs.srv import SetBool
        self.node, self.SetBool = node, SetBool
        self.attitude, self.diag = [], []
        node.create_subscription(Imu, '/attitude', self.attitude.append, qos_profile_sensor_data)
        node.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, 10)
        self.esc = []
        node.create_subscription(JointState, '/esc_command', self.esc.append, QoSProfile(depth=1))
        self.arm_client = node.create_client(SetBool, '/serial_bridge/arm')
        self.link = str(tmp_path / 'stand')
        self.control = str(tmp_path / 'control')
        self.events = tmp_path / 'events.jsonl'

    def arm(self, on=True):
        assert self.arm_client.wait_for_service(timeout_sec=10.0)
        future = self.arm_client.call_async(self.SetBool.Request(data=on))
        assert spin_until(self.node, future.done, timeout=5.0)
        return future.result()

    def arm_when_fresh(self, tries=10):
        """
        Arm; retry while the refusal is a momentarily stale link (a starved process).

        The bridge refuses to arm when telemetry is older than 100 ms or the round trip is
        over 120 ms: on a machine loaded by other jobs that happens for a moment and is the
        check working. Any other refusal, or one that lasts `tries` attempts, is returned.
        """
        for _ in range(tries):
            response = self.arm(True)
            if response.success or not any(w in response.message
                                           for w in ('telemetry', 'round trip')):
                return response
            self.spin(0.3)
        return response

    def wait_controller(self):
        n = len(self.esc)
        assert spin_until(self.node, lambda: len(self.esc) > n + 10, timeout=20.0)

    def spin(self, seconds):
        spin_until(self.node, lambda: False, timeout=seconds)

    def diagnostics(self):
        """Wait for the bridge's next /diagnostics status; return its key/values as a dict."""
        n = len(self.diag)

        def mine():
            return next((s for m in self.diag[n:] for s in m.status
                         if s.name == 'serial_bridge: link'), None)
        assert spin_until(self.node, lambda: mine() is not None, timeout=3.0), \
            'no /diagnostics from serial_bridge in 3 s'
        return {kv.key: kv.value for kv in mine().values}

    def assert_alone(self, ours):
        """Fail with one sentence when nodes of another session share this ROS domain."""
        names = {n for n, _ in self.node.get_node_names_and_namespaces()}
        foreign = sorted(names - set(ours) - {self.node.get_name()})
        assert not foreign, (f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')} is shared with "
                             f'nodes of another session {foreign}: results would be cross-talk.')

    def fault(self, line):
        """Send a fault request; return the monotonic time just before it was written."""
        sent = time.monotonic()
        with open(self.control, 'w') as fifo:
            fifo.write(line + '\n')
        return sent

    def read_events(self):
        return [json.loads(x) for x in self.events.read_text().splitlines() if x.strip()]


def _start_board(start_process, graph, *extra):
    return start_process(PYTHON, '-m', 'quad_serial_bridge.virtual_arduino', '--link',
                         graph.link, '--control', graph.control, '--events',
                         str(graph.events), *extra)


def _start_all(start_node, start_process, graph, tmp_path):
    board = _start_board(start_process, graph)
    assert spin_until(graph.node, lambda: os.path.exists(graph.link), timeout=30.0), board.log()
    bridge = start_node('quad_serial_bridge', 'serial_bridge', '--ros-args', '-p',
                        f'port:={graph.link}')
    assert spin_until(graph.node, lambda: len(graph.attitude) > 10, timeout=20.0), bridge.log()
    graph.assert_alone({'serial_bridge'})
    return board, bridge


def _first(events, after, pred):
    return next((e for e in events if e['t'] > after and pred(e)), None)


def _drop_and_stop(events, t_fault):
    """Return (the `drop` fault injected at t_fault, the board's first stop after its last frame).

    The stop is the first disarmed output or watchdog trip after the last telemetry frame the
    board sent before the drop (None if there was none).
    """
    fault = _first(events, t_fault, lambda e: e['event'] == 'fault' and e['kind'] == 'drop')
    stop = _first(events, fault['last_telemetry_t'],
                  lambda e: e['event'] in ('outputs', 'watchdog_trip') and not e['armed'])
    return fault, stop


def _wait_drop_and_stop(graph, t_fault, timeout_s=2.0):
    """
    `_drop_and_stop` of the board's event file once its stop is written (or after timeout_s).

    The board stamps a frame when it reads it and writes the event line after: beside two busy
    processes the line can land after the bridge's reply (a clean clone's serial pass).
    """
    deadline = time.monotonic() + timeout_s
    while True:
        fault, stop = _drop_and_stop(graph.read_events(), t_fault)
        if stop is not None or time.monotonic() > deadline:
            return fault, stop
        graph.spin(0.05)


@pytest.fixture
def graph(rclpy_node, tmp_path):
    return Graph(rclpy_node, tmp_path)


@pytest.mark.serial
def test_relay_arm_silent_controller_and_reconnect(graph, start_node, start_process, tmp_path):
    board, bridge = _start_all(start_node, start_process, graph, tmp_path)
    # GIVEN telemetry relayed at ~50 Hz, stamped, with the Imu contract.
    n0 = len(graph.attitude)
    graph.spin(1.0)
    assert 40 <= len(graph.attitude) - n0 <= 60
    msg = graph.attitude[-1]
    assert msg.header.frame_id == 'stand' and msg.linear_acceleration_covariance[0] == -1.0
    # WHEN arming without a controller THEN it is refused with a reason.
    refused = graph.arm(True)
    assert not refused.success and 'esc_command' in refused.message
    # WHEN a controller runs THEN arming succeeds and its commands reach the board.
    script = tmp_path / 'pd_controller.py'
    script.write_text(CONTROLLER)
    controller = start_process(PYTHON, str(script))
    graph.wait_controller()
    armed = graph.arm_when_fresh()
    assert armed.success, armed.message
    graph.spin(2.0)
    events = graph.read_events()
    flying = [e for e in events if e['event'] == 'outputs' and e['armed']
              and max(e['esc_us']) > 1100]
    assert flying, 'the controller commands never reached the board outputs'
    assert abs(graph.attitude[-1].orientation.x) < 0.05   # held level
    # WHEN the controller goes silent THEN the board gets the stop pulse within ~100 ms.
    controller.stop()
    graph.spin(1.0)
    events = graph.read_events()
    last_cmd = [e for e in events if e['event'] == 'command' and e['arm']
                and max(e['esc_us']) > 1100][-1]
    stop = _first(events, last_cmd['t'], lambda e: e['event'] in ('outputs', 'watchdog_trip')
                  and max(e['esc_us']) <= 1000)
    assert stop is not None
    silent_to_stop_ms = (stop['t'] - last_cmd['t']) * 1e3
    print(f'silent controller: stop pulse {silent_to_stop_ms:.1f} ms after the last command '
          f'({stop["event"]})')
    assert silent_to_stop_ms <= 100.0 + 5.0    # the board's timeline (see the module doc)
    assert graph.diagnostics()['armed'] == 'False'
    # WHEN the port disappears and comes back THEN the bridge reconnects, disarmed.
    # (3 s: the 1 Hz diagnostics may take a second to show it on a loaded machine.)
    graph.fault('disconnect 3.0')
    graph.spin(0.5)
    assert bridge.alive()
    assert graph.diagnostics()['link_state'] in ('missing', 'waiting')
    assert spin_until(graph.node, lambda: graph.diagnostics()['link_state'] == 'up', 10.0)
    d = graph.diagnostics()
    assert d['reconnects'] == '1' and d['armed'] == 'False'
    assert bridge.alive() and board.alive()


@pytest.mark.serial
def test_faults_are_counted_and_a_dead_link_stops_the_motors(graph, start_node, start_process,
                                                             tmp_path):
    board, bridge = _start_all(start_node, start_process, graph, tmp_path)
    script = tmp_path / 'pd_controller.py'
    script.write_text(CONTROLLER)
    start_process(PYTHON, str(script))
    graph.wait_controller()
    base = graph.diagnostics()
    for line, key, at_least in (('garbage 300', 'bytes_skipped', 100),
                                ('bitflip 6', 'crc_errors', 3),
                                ('truncate 4', 'crc_errors', 2),
                                ('drop 5', 'frames_lost', 5)):
        graph.fault(line)
        graph.spin(1.2)
        now = graph.diagnostics()
        assert int(now[key]) - int(base[key]) >= at_least, (line, base, now)
        assert bridge.alive() and now['link_state'] == 'up'
        base = now
    # Dead link while armed: the board stops the motors on its own watchdog.
    assert graph.arm_when_fresh().success
    graph.spin(1.0)
    t_fault = graph.fault('stall 1.0')
    graph.spin(1.5)
    events = graph.read_events()
    stall = _first(events, t_fault, lambda e: e['event'] == 'fault' and e['kind'] == 'stall')
    assert stall is not None, 'the board never started the stall'
    trip = _first(events, stall['t'], lambda e: e['event'] == 'watchdog_trip')
    assert trip is not None
    assert not [e for e in events if e['event'] == 'command' and stall['t'] < e['t'] < trip['t']]
    dead_to_stop_ms = (trip['t'] - stall['t']) * 1e3
    print(f'dead link: stop pulse {dead_to_stop_ms:.1f} ms after the link died (board read '
          f'the fault {1e3 * (stall["t"] - t_fault):.1f} ms after it was sent; the trip was '
          f'seen {1e3 * (trip["noticed_t"] - trip["t"]):.1f} ms after its deadline)')
    assert dead_to_stop_ms <= 100.0 + 5.0
    d = graph.diagnostics()
    assert d['armed'] == 'False' and d['link_state'] == 'up' and bridge.alive()
    # Delayed telemetry: stale for the bridge, which refuses to arm.
    graph.fault('delay 0.3')
    graph.spin(1.0)
    refused = graph.arm(True)
    assert not refused.success and 'telemetry' in refused.message
    graph.fault('delay 0')
    graph.spin(1.0)
    assert graph.arm_when_fresh().success
    assert bridge.alive()


def test_missing_port_at_start_is_one_sentence_then_connects(graph, start_node, start_process,
                                                             tmp_path):
    bridge = start_node('quad_serial_bridge', 'serial_bridge', '--ros-args', '-p',
                        f'port:={graph.link}')
    graph.spin(3.0)
    assert bridge.alive()
    log = bridge.log()
    assert log.count('is missing') == 1 and 'Traceback' not in log, log
    _start_board(start_process, graph)
    assert spin_until(graph.node, lambda: len(graph.attitude) > 10, timeout=30.0), bridge.log()
    assert graph.diagnostics()['link_state'] == 'up'
