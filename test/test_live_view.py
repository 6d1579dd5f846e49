"""
The live view (DESIGN §8c): a Foxglove WebSocket server in front of the running graph.

GIVEN plant_sim (real time, 50 Hz), the controller and the setpoint player as real processes and
`ros2 run quad_logging live_view` WHEN a plain WebSocket client (test/foxglove_client.py) connects
and subscribes THEN it sees every graph topic advertised as CDR with its ros2msg schema, decodes
every message with that advertised schema (mcap-ros2-support, not the server's library), gets
/attitude at 50 Hz, a world -> stand transform and the attitude in degrees that match each
/attitude sample, and every path of the committed layout names a served field. The same server
replays a bag with its recorded log times and the bag's clock.
"""
import math
import re
import socket
import subprocess
import sys
import time

import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / 'test'))
for pkg in ('quad_logging', 'quad_attitude_control'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from foxglove_client import FoxgloveClient  # noqa: E402
from quad_attitude_control import interface as itf  # noqa: E402

PID_FILE = str(ROOT / 'config' / 'controller' / 'pid.yaml')
PLANT_FILE = str(ROOT / 'config' / 'plant_sim.yaml')
LAYOUT = ROOT / 'config' / 'foxglove' / 'stand_layout.json'
GRAPH_TOPICS = {itf.absolute(itf.ATTITUDE_TOPIC): itf.ATTITUDE_TYPE, itf.absolute(itf.ESC_TOPIC): itf.ESC_TYPE,
                itf.absolute(itf.STATE_TOPIC): itf.STATE_TYPE, itf.absolute(itf.SETPOINT_TOPIC): itf.SETPOINT_TYPE,
                itf.absolute(itf.DIAGNOSTICS_TOPIC): 'diagnostic_msgs/msg/DiagnosticArray'}
DERIVED = ('/live_view/tf', '/live_view/attitude_deg', '/live_view/controller',
           '/live_view/link')


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def layout_paths():
    """Yield every plot path ('/topic.field' or '/topic.field[i]') of the committed layout."""
    import json

    def walk(node):
        if isinstance(node, dict):
            if 'value' in node and isinstance(node['value'], str) and \
                    node['value'].startswith('/'):
                yield node['value']
            for v in node.values():
                yield from walk(v)
        elif isinstance(node, list):
            for v in node:
                yield from walk(v)
    yield from walk(json.loads(LAYOUT.read_text()))


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.mark.serial
def test_live_view_serves_the_graph_to_a_websocket_client(start_node, tmp_path):
    port = free_port()
    start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
               '-p', 'mode:=realtime', '-p', 'sensor.noise:=false')
    start_node('quad_attitude_control', 'controller', '--ros-args', '--params-file', PID_FILE)
    # The player waits for the controller's reader (wait_for_nodes) and 2 readers in all: the
    # live view too, so the schedule goes out while the view is subscribed (it would get the
    # transient-local history later too, docs/logging.md)
    player = start_node('quad_scenarios', 'setpoint_player', '--ros-args',
                        '-p', 'scenario:=pulse', '-p', 'wait_for_subscribers:=2')
    view = start_node('quad_logging', 'live_view', '--ros-args', '-p', f'port:={port}',
                      '-p', 'discovery_period_s:=0.5')
    client = FoxgloveClient(f'ws://127.0.0.1:{port}')
    try:
        wanted = set(GRAPH_TOPICS) | set(DERIVED)
        assert client.pump(40, until=lambda: wanted <= set(client.topics())), (
            sorted(client.topics()), view.log())
        topics = client.topics()
        for topic, msgtype in GRAPH_TOPICS.items():
            channel = topics[topic]
            assert (channel['encoding'], channel['schemaName'], channel['schemaEncoding']) == \
                ('cdr', msgtype, 'ros2msg'), channel
        assert 'MSG: geometry_msgs/Quaternion' in topics[itf.absolute(itf.ATTITUDE_TOPIC)]['schema']
        # foxglove-sdk 0.30.3 may refuse a subscribe sent right after a channel's advertise
        # ("attempted to subscribe to unknown channel"): let the server settle first
        client.pump(1.0)
        topics = client.topics()
        assert client.subscribe(None) == len(topics)
        client.pump(2.0)                             # subscriptions settle
        # the window starts once the schedule is in effect: before its first breakpoint the
        # view has no setpoint and leaves the *_setpoint fields out (clean clone cc30,
        # 2026-12-21: a late player start gave samples without them, KeyError 'roll_setpoint')
        played = re.compile(r'playing scenario .* from t = ([0-9.]+) s')
        assert client.pump(40, until=lambda: played.search(player.log())), player.log()
        start_s = float(played.search(player.log()).group(1))
        client.pump(max(0.0, start_s + 0.2 - time.time()))
        client.messages.clear()
        client.pump(4.0)
        attitude = [(t, client.decode(itf.absolute(itf.ATTITUDE_TOPIC), p))
                    for t, _, p in client.received(itf.absolute(itf.ATTITUDE_TOPIC))]
        span_s = (attitude[-1][0] - attitude[0][0]) * 1e-9
        rate = (len(attitude) - 1) / span_s
        assert 45.0 <= rate <= 55.0, rate
        assert all(m.header.frame_id == itf.FRAME_ID for _, m in attitude)
        for topic in set(GRAPH_TOPICS) | set(DERIVED) - {'/live_view/link'}:
            received = client.received(topic)
            if topic not in (itf.absolute(itf.SETPOINT_TOPIC), itf.absolute(itf.DIAGNOSTICS_TOPIC)):
                assert len(received) >= 0.8 * len(attitude), (topic, len(received))
            for _, _, payload in received:
                client.decode(topic, payload)            # every message decodes
        assert client.received(itf.absolute(itf.DIAGNOSTICS_TOPIC)), 'no /diagnostics served'
        # the derived channels match the /attitude sample they come from
        by_stamp = {stamp_ns(m): m.orientation for _, m in attitude}
        by_log_time = {t: m.orientation for t, m in attitude}
        tf = [client.decode('/live_view/tf', p) for _, _, p in client.received('/live_view/tf')]
        matched = 0
        for msg in tf:
            (transform,) = msg.transforms
            assert (transform.header.frame_id, transform.child_frame_id) == ('world', 'stand')
            q = by_stamp.get(stamp_ns(transform))
            if q is not None:
                r = transform.transform.rotation
                assert (r.x, r.y, r.z, r.w) == (q.x, q.y, q.z, q.w)
                matched += 1
        assert matched >= 0.8 * len(attitude)
        matched = 0
        for t, _, payload in client.received('/live_view/attitude_deg'):
            values = client.decode('/live_view/attitude_deg', payload)
            q = by_log_time.get(t)
            if q is not None:
                euler = itf.quaternion_to_euler(q.x, q.y, q.z, q.w)
                for i, axis in enumerate(itf.AXES):
                    assert math.isclose(values[axis], math.degrees(euler[i]), abs_tol=1e-9)
                    # the pulse scenario's levels (config/scenarios/pulse.yaml) [deg]
                    assert round(values[f'{axis}_setpoint'], 9) in (0.0, 15.0, -15.0), values
                matched += 1
        assert matched >= 0.8 * len(attitude)
        check_layout_paths(client)
    finally:
        client.close()


def check_layout_paths(client):
    """Every path of the layout names an advertised channel and a field it carries."""
    import json
    topics = client.topics()
    last = {}
    for topic in topics:
        received = client.received(topic)
        if received:
            last[topic] = client.decode(topic, received[-1][2])
    paths = list(layout_paths())
    assert len(paths) >= 20
    for path in paths:
        topic, _, field = path.partition('.')
        assert topic in topics, path
        name, _, index = field.partition('[')
        if topics[topic]['encoding'] == 'json':
            schema = json.loads(topics[topic]['schema'])
            if topic in last:
                assert name in last[topic], path
            else:
                assert name in schema.get('properties', {}), path
        else:
            value = getattr(last[topic], name)
            if index:
                assert int(index.rstrip(']')) < len(value), path


def test_committed_layout_is_the_generated_one():
    proc = subprocess.run([sys.executable, '-m', 'quad_logging.live_layout', '--check',
                           '--out', str(LAYOUT)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def write_attitude_bag(path):
    """Write 2 s of 50 Hz /attitude (roll 0.01 rad per sample); return (folder, stamps)."""
    from quad_logging.bag import BagBuffer
    from quad_logging.live_feed import TYPESTORE
    t = TYPESTORE.types
    buffer = BagBuffer()
    start = 100 * 1_000_000_000
    stamps = [start + k * 20_000_000 for k in range(100)]        # 2 s at 50 Hz
    for k, s in enumerate(stamps):
        quat = itf.euler_to_quaternion(0.01 * k, 0.0, 0.0)
        msg = t['sensor_msgs/msg/Imu'](
            header=t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](
                sec=s // 1_000_000_000, nanosec=s % 1_000_000_000), frame_id='stand'),
            orientation=t['geometry_msgs/msg/Quaternion'](*quat),
            orientation_covariance=__import__('numpy').zeros(9),
            angular_velocity=t['geometry_msgs/msg/Vector3'](0.0, 0.0, 0.0),
            angular_velocity_covariance=__import__('numpy').zeros(9),
            linear_acceleration=t['geometry_msgs/msg/Vector3'](0.0, 0.0, 0.0),
            linear_acceleration_covariance=__import__('numpy').zeros(9))
        buffer.add(itf.absolute(itf.ATTITUDE_TOPIC), itf.ATTITUDE_TYPE, s,
                   TYPESTORE.serialize_cdr(msg, itf.ATTITUDE_TYPE))
    return buffer.write(path), stamps


def test_live_view_replays_a_bag_with_its_times(start_node, tmp_path):
    bag, stamps = write_attitude_bag(tmp_path / 'replay')
    start = stamps[0]
    port = free_port()
    start_node('quad_logging', 'live_view', '--ros-args', '-p', f'port:={port}',
               '-p', f'bag:={bag}', '-p', 'rate:=2.0', '-p', 'loop:=true')
    client = FoxgloveClient(f'ws://127.0.0.1:{port}')
    try:
        assert client.pump(60, until=lambda: itf.absolute(itf.ATTITUDE_TOPIC) in client.topics())
        assert client.server_info and 'time' in client.server_info['capabilities']
        client.pump(1.0)                     # see the subscribe race above
        client.subscribe(None)

        def seen():
            return {t for t, _, _ in client.received(itf.absolute(itf.ATTITUDE_TOPIC))}

        assert client.pump(60, until=lambda: set(stamps) <= seen()), len(seen())
        assert seen() <= set(stamps)                     # log times are the bag's
        for t, _, payload in client.received(itf.absolute(itf.ATTITUDE_TOPIC)):
            assert stamp_ns(client.decode(itf.absolute(itf.ATTITUDE_TOPIC), payload)) == t
        assert client.times and all(start <= x <= stamps[-1] for x in client.times)
        assert client.received('/live_view/tf')
    finally:
        client.close()


def test_live_view_accepts_each_foxglove_subprotocol(start_node, tmp_path):
    """
    Issue 26: a client offering only `foxglove.websocket.v1` (the ws-protocol spec's name) got
    HTTP 400 from the SDK's server. Each subprotocol alone: the handshake selects it and the
    client gets serverInfo and the replayed bag's channel.
    """
    import time
    bag, _ = write_attitude_bag(tmp_path / 'replay')
    port = free_port()
    node = start_node('quad_logging', 'live_view', '--ros-args', '-p', f'port:={port}',
                      '-p', f'bag:={bag}')
    for subprotocol in ('foxglove.websocket.v1', 'foxglove.sdk.v1'):
        deadline = time.monotonic() + 60
        while True:
            try:
                client = FoxgloveClient(f'ws://127.0.0.1:{port}', subprotocols=[subprotocol])
                break
            except Exception as exc:          # not listening yet; a refusal stays refused
                assert time.monotonic() < deadline, f'{subprotocol}: {exc}\n{node.log()}'
                time.sleep(0.5)
        try:
            assert client.ws.subprotocol == subprotocol
            assert client.pump(30, until=lambda: itf.absolute(itf.ATTITUDE_TOPIC)
                               in client.topics()), subprotocol
            assert client.server_info['op'] == 'serverInfo'
        finally:
            client.close()


# serial: lost 1 of 100 replayed messages beside 3 other workers (the replay now waits
# live_replay.SUBSCRIBE_GRACE_S after the first subscription, too).
@pytest.mark.serial
def test_a_replay_waits_for_the_first_subscription(start_node, tmp_path):
    """
    Issue 26: the replay started with the node, so a viewer connecting 10 s later missed 10 s
    of a 16 s bag. Without `loop`, a client that connects after the bag's length has passed
    still gets every message: the replay starts on the first subscription.
    """
    import time
    bag, stamps = write_attitude_bag(tmp_path / 'replay')       # 2 s
    port = free_port()
    node = start_node('quad_logging', 'live_view', '--ros-args', '-p', f'port:={port}',
                      '-p', f'bag:={bag}')
    deadline = time.monotonic() + 60
    while 'Foxglove WebSocket server on' not in node.log():
        assert time.monotonic() < deadline, node.log()
        time.sleep(0.2)
    time.sleep(4.0)                                 # longer than the bag
    client = FoxgloveClient(f'ws://127.0.0.1:{port}')
    try:
        assert client.pump(60, until=lambda: itf.absolute(itf.ATTITUDE_TOPIC) in client.topics())
        client.pump(1.0)                     # see the subscribe race (TEAM_NOTES)
        client.subscribe(None)
        topic = itf.absolute(itf.ATTITUDE_TOPIC)
        assert client.pump(30, until=lambda: len(client.received(topic)) >= len(stamps)), \
            (len(client.received(topic)), node.log())
        assert sorted(t for t, _, _ in client.received(topic)) == stamps
        assert 'replay waits for a client to subscribe' in node.log()
    finally:
        client.close()
