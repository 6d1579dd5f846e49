"""
Bags every reader accepts (DESIGN §8c): per-episode demo bags read by two independent readers.

GIVEN plant_sim (lockstep) and the controller as real processes WHEN GraphSession flies two
short episodes one after the other (the second starts at ~3 s of simulated time, as the demo's
variant k starts at 30(k-1) s) and each episode's bag is written THEN both rosbags and mcap +
mcap-ros2-support decode every message; the counts, start and end in metadata.yaml equal what
the readers count and see; each bag starts at its episode's first /attitude sample and lasts
the episode (not 0 ... 6 s); every log time is its message's sample time; every topic carries
the QoS its publishers offered.
"""
import sys

import yaml

from conftest import ROOT

for pkg in ('quad_tuning', 'quad_scenarios', 'quad_logging', 'quad_attitude_control',
            'quad_plant_sim'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from quad_attitude_control import interface as itf  # noqa: E402
from quad_scenarios.scenario import load_scenario  # noqa: E402
from quad_tuning.outputs import load_parameter_file  # noqa: E402
import pytest

# Serial (test/conftest.py, docs/testing.md), except the lockstep episodes' bags (simulated
# time, no bound on the wall clock): a played bag's replayed samples, best effort on the wall
# clock, were lost beside 3 other workers on 2 cores in a clean-clone run (2026-12-20).

PLANT_FILE = str(ROOT / 'config' / 'plant_sim.yaml')
SHORT = """
duration_s: 3.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0], [1, 10]]
  pitch: [[0, 0], [2, -10]]
  yaw: [[0, 0]]
plant:
  noise: false
"""


def fly_two_episodes(start_node, rclpy_node, tmp_path):
    from quad_tuning.graph_session import GraphSession
    start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
               '-p', 'mode:=lockstep', '-p', 'sensor.noise:=false')
    start_node('quad_attitude_control', 'controller', '--ros-args', '-p', 'use_sim_time:=true',
               '-p', 'watchdog_s:=10.0')
    path = tmp_path / 'short.yaml'
    path.write_text(SHORT)
    scenario = load_scenario(str(path))
    params = load_parameter_file(ROOT / 'config' / 'tuned' / 'adaptive_it2_nl_fopid.yaml')
    params['variant'] = 'adaptive_it2_nl_fopid'
    session = GraphSession(rclpy_node, rclpy_node.executor_for_test)
    session.wait_for_graph(timeout_s=60.0)
    bags = []
    for k in range(2):
        run = session.run_episode(scenario, params=params, timeout_s=180.0)
        bags.append((run['bag'].write(tmp_path / f'episode{k}'), run['t0_ns']))
    return scenario, bags


def metadata(bag):
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def read_with_rosbags(bag):
    """Return [(topic, log time, message)] decoded by rosbags, and its reader's figures."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    out = []
    with Reader(bag) as reader:
        for connection, t, data in reader.messages():
            out.append((connection.topic, t, store.deserialize_cdr(data, connection.msgtype)))
        figures = (reader.message_count, reader.start_time, reader.end_time)
    return out, figures


def read_with_mcap(bag):
    """Return [(topic, log time, message)] decoded by mcap-ros2-support, and the summary."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    (file,) = bag.glob('*.mcap')
    out = []
    with open(file, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
            out.append((channel.topic, message.log_time, decoded))
        summary = reader.get_summary()
    return out, summary


def stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_episode_bags_read_by_rosbags_and_mcap(start_node, rclpy_node, tmp_path):
    scenario, bags = fly_two_episodes(start_node, rclpy_node, tmp_path)
    period = round(1e9 / scenario.rate_hz)
    assert bags[1][1] >= bags[0][1] + scenario.n_samples * period   # later in simulated time
    for bag, t0 in bags:
        meta = metadata(bag)
        counts = {t['topic_metadata']['name']: t['message_count']
                  for t in meta['topics_with_message_count']}
        by_rosbags, (count, start, end) = read_with_rosbags(bag)
        by_mcap, summary = read_with_mcap(bag)
        assert len(by_rosbags) == len(by_mcap) == meta['message_count'] == count
        for messages in (by_rosbags, by_mcap):
            for topic, n in counts.items():
                assert sum(1 for m in messages if m[0] == topic) == n, topic
        channels = {c.id: c.topic for c in summary.channels.values()}
        assert {channels[i]: n for i, n in summary.statistics.channel_message_counts.items()} \
            == counts
        # the timeline: from the episode's first sample to its last, as every reader sees it
        first = meta['starting_time']['nanoseconds_since_epoch']
        duration = meta['duration']['nanoseconds']
        assert first == t0 == start == summary.statistics.message_start_time
        assert first + duration == end - 1 == summary.statistics.message_end_time
        assert duration == (scenario.n_samples - 1) * period
        assert counts[itf.absolute(itf.ATTITUDE_TOPIC)] == scenario.n_samples
        # log time = sample time; the zero-stamped setpoint took effect at the episode start
        for topic, t, msg in by_mcap:
            if topic == itf.absolute(itf.SETPOINT_TOPIC) and stamp(msg) == 0:
                assert t == t0
            else:
                assert t == stamp(msg), topic
        for (_, t_a, m_a), (_, t_b, m_b) in zip(by_rosbags, by_mcap):
            assert t_a == t_b and stamp(m_a) == stamp(m_b)
        # offered QoS as the publishers offered it: plant_sim's lockstep /attitude is reliable
        qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
               for t in meta['topics_with_message_count']}
        assert all(qos[topic] for topic in counts), qos
        assert [q['reliability'] for q in qos[itf.absolute(itf.ATTITUDE_TOPIC)]] == ['reliable']
        assert [q['reliability'] for q in qos[itf.absolute(itf.SETPOINT_TOPIC)]] == ['reliable']


@pytest.mark.serial
def test_played_demo_bag_reaches_topic_echo_and_the_controller(
        start_node, rclpy_node, tmp_path):
    """
    GIVEN an episode's bag and the controller (reset), with the plant stopped WHEN `ros2 bag
    play` republishes its /attitude and /attitude_setpoint THEN `ros2 topic echo` prints a
    replayed sample and the controller answers every replayed sample with the command it gave
    in flight (same inputs, same law: the bag is the flight).
    """
    import subprocess
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger
    from conftest import spin_until
    from quad_tuning.graph_session import GraphSession
    plant = start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
                       '-p', 'mode:=lockstep', '-p', 'sensor.noise:=false')
    start_node('quad_attitude_control', 'controller', '--ros-args', '-p', 'use_sim_time:=true',
               '-p', 'watchdog_s:=10.0')
    path = tmp_path / 'short.yaml'
    path.write_text(SHORT)
    scenario = load_scenario(str(path))
    params = load_parameter_file(ROOT / 'config' / 'tuned' / 'adaptive_it2_nl_fopid.yaml')
    params['variant'] = 'adaptive_it2_nl_fopid'
    session = GraphSession(rclpy_node, rclpy_node.executor_for_test)
    session.wait_for_graph(timeout_s=60.0)
    run = session.run_episode(scenario, params=params, timeout_s=180.0)
    bag = run['bag'].write(tmp_path / 'episode')
    flown, _ = read_with_rosbags(bag)
    flown_esc = {stamp(m): tuple(m.effort) for t, _, m in flown if t == itf.absolute(itf.ESC_TOPIC)}
    plant.stop()
    reset = rclpy_node.create_client(Trigger, '/attitude_controller/reset')
    assert reset.wait_for_service(timeout_sec=10)
    future = reset.call_async(Trigger.Request())
    assert spin_until(rclpy_node, future.done, timeout=10) and future.result().success
    replayed = {}
    # The controller's answers as /controller/state carries them (esc1..esc4 of each sample;
    # keep last 20000, repaired): /esc_command keeps the last 1, and a reader here may lose some.
    names = list(itf.ESC_NAMES)
    rclpy_node.create_subscription(
        JointState, itf.absolute(itf.STATE_TOPIC),
        lambda m: replayed.setdefault(stamp(m), tuple(m.position[m.name.index(n)]
                                                      for n in names)), 1000)
    readers = rclpy_node.count_subscribers(itf.absolute(itf.ATTITUDE_TOPIC))
    echo = subprocess.Popen(
        [sys.executable, '-m', 'ros2cli_lite', 'topic', 'echo', '--once', itf.absolute(itf.ATTITUDE_TOPIC),
         itf.ATTITUDE_TYPE], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # echo's subscription is up before the first sample
    assert spin_until(rclpy_node, lambda: rclpy_node.count_subscribers(
        itf.absolute(itf.ATTITUDE_TOPIC)) > readers, timeout=60), 'echo never subscribed'
    play = subprocess.Popen(
        [sys.executable, '-m', 'ros2cli_lite', 'bag', 'play', str(bag), '--clock',
         '--delay', '1', '--topics', itf.absolute(itf.ATTITUDE_TOPIC), itf.absolute(itf.SETPOINT_TOPIC)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert spin_until(rclpy_node, lambda: play.poll() is not None, timeout=90), 'play hung'
    spin_until(rclpy_node, lambda: len(replayed) >= scenario.n_samples, timeout=3)
    assert play.returncode == 0, play.communicate()
    out, err = echo.communicate(timeout=30)
    assert echo.returncode == 0, err
    assert out.startswith('header:\n  stamp:\n    sec: ') and "frame_id: stand" in out
    assert out.endswith('---\n')
    answered = [s for s in flown_esc if s in replayed]
    missed = sorted(round((s - min(flown_esc)) / 2e7) for s in flown_esc if s not in replayed)
    assert len(answered) >= 0.95 * scenario.n_samples, (len(answered), len(flown_esc), missed)
    assert all(replayed[s] == flown_esc[s] for s in answered)
