"""
`ros2 bag record | info | play` (ros2cli_lite on rosbags) against plain rclpy nodes.

The command runs as a user runs it (`python -m ros2cli_lite bag ...`, its own process). The
publisher is test/counting_publisher.py (plain rclpy, no project code): N messages at 50 Hz on a
best-effort Imu, a reliable depth-1 JointState and a transient-local String topic. Recording
loses none of them; both rosbags and mcap + mcap-ros2-support read the bag; `info` prints
rosbag2's format; `play` republishes them (in order, at --rate, only --topics, with --loop,
/clock with --clock) to a plain subscriber in the test process.
"""
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from conftest import spin_until
import pytest

# Serial (test/conftest.py, docs/testing.md), except `record -a --max-duration` (more than 50
# of ~300 messages per topic, 6-30 s of wall time): the other tests count every best-effort
# sample recorded or played (a played bag lost its first samples beside 3 other workers on
# 2 cores in a clean-clone run, 2026-12-20).

HERE = Path(__file__).resolve().parent
PUBLISHER = HERE / 'counting_publisher.py'
TOPICS = ('/plain/imu', '/plain/joints', '/plain/text')
N = 200


def ros2_popen(*args, cwd=None):
    return subprocess.Popen([sys.executable, '-m', 'ros2cli_lite', *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def ros2(*args, timeout=60, cwd=None):
    proc = ros2_popen(*args, cwd=cwd)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f'ros2 {" ".join(args)} timed out:\n{out}\n{err}')
    return subprocess.CompletedProcess(args, proc.returncode, out, err)


def record_counted(start_process, bag, *record_args, count=N):
    """Record the counting publisher's `count` messages per topic into `bag`; return the log."""
    pub = start_process(sys.executable, PUBLISHER, '--count', str(count), '--rate', '50',
                        '--delay', '1.0', '--wait-subscribers')
    rec = ros2_popen('bag', 'record', '-o', str(bag), *record_args)
    deadline = time.monotonic() + 60
    while 'published' not in pub.log():
        assert time.monotonic() < deadline, 'the publisher never finished:\n' + pub.log()
        assert rec.poll() is None, rec.communicate()
        time.sleep(0.2)
    time.sleep(1.0)                       # the last reliable samples reach the recorder
    rec.send_signal(signal.SIGINT)
    try:
        out, err = rec.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        rec.kill()                        # never leave a recorder on the test domain
        out, err = rec.communicate()
        raise AssertionError('ros2 bag record did not stop on SIGINT:\n' + err)
    assert rec.returncode == 0, err
    return err


def read_rosbags(bag):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        return [(c.topic, t, store.deserialize_cdr(d, c.msgtype)) for c, t, d in reader.messages()]


def read_mcap(bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    (file,) = Path(bag).glob('*.mcap')
    with open(file, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(c.topic, m.log_time, d) for _, c, m, d in reader.iter_decoded_messages()]


def sequence(msg):
    """The k a counting_publisher message carries."""
    return int(msg.data.split()[1]) if hasattr(msg, 'data') else msg.header.stamp.sec


def metadata(bag):
    return yaml.safe_load((Path(bag) / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']


@pytest.mark.serial
def test_record_loses_nothing_and_both_readers_decode(start_process, tmp_path):
    bag = tmp_path / 'flight'
    log = record_counted(start_process, bag, *TOPICS)
    for line in ("Subscribed to topic '/plain/imu'", 'Recording...',
                 'All requested topics are subscribed. Stopping discovery...',
                 'Recording stopped'):
        assert re.search(r'\[INFO\] \[\d+\.\d{9}\] \[rosbag2_recorder\]: ' + re.escape(line),
                         log), line
    for reader in (read_rosbags, read_mcap):
        messages = reader(bag)
        for topic in TOPICS:
            seq = [sequence(m) for t, _, m in messages if t == topic]
            assert seq == list(range(1, N + 1)), (reader.__name__, topic, len(seq))
        times = [t for _, t, _ in messages]
        assert times == sorted(times)
    meta = metadata(bag)
    assert meta['message_count'] == 3 * N
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in meta['topics_with_message_count']}
    assert [q['reliability'] for q in qos['/plain/imu']] == ['best_effort']
    assert [q['reliability'] for q in qos['/plain/joints']] == ['reliable']
    assert [q['durability'] for q in qos['/plain/text']] == ['transient_local']


@pytest.mark.serial
def test_info_prints_rosbag2_format(start_process, tmp_path):
    bag = tmp_path / 'flight'
    record_counted(start_process, bag, '--topics', *TOPICS, count=50)
    info = ros2('bag', 'info', str(bag))
    assert info.returncode == 0, info.stderr
    lines = info.stdout.split('\n')
    assert lines[0] == ''
    assert lines[1] == 'Files:             flight.mcap'
    assert re.fullmatch(r'Bag size:          \d+\.\d KiB', lines[2])
    assert lines[3] == 'Storage id:        mcap'
    assert re.fullmatch(r'Duration:          \d+\.\d{9}s', lines[5])
    time_point = r'[A-Z][a-z]{2} [ \d]\d \d{4} \d\d:\d\d:\d\d\.\d{9} \(\d+\.\d{9}\)'
    assert re.fullmatch('Start:             ' + time_point, lines[6])
    assert re.fullmatch('End:               ' + time_point, lines[7])
    assert lines[8] == 'Messages:          150'
    assert lines[9] == ('Topic information: Topic: /plain/imu | Type: sensor_msgs/msg/Imu | '
                        'Count: 50 | Serialization Format: cdr')
    assert lines[10] == (' ' * 19 + 'Topic: /plain/joints | Type: sensor_msgs/msg/JointState | '
                         'Count: 50 | Serialization Format: cdr')
    assert lines[12:] == ['Service:           0', 'Service information: ', '']
    meta = metadata(bag)
    duration_ns = int(lines[5].split()[1].rstrip('s').replace('.', ''))
    assert duration_ns == meta['duration']['nanoseconds']
    names = ros2('bag', 'info', '-t', str(bag))
    assert names.stdout.split() == list(TOPICS)
    missing = ros2('bag', 'info', str(tmp_path / 'nope'))
    assert missing.returncode == 2 and "Bag path '" in missing.stderr


def test_record_all_and_max_duration(start_process, tmp_path):
    pub = start_process(sys.executable, PUBLISHER, '--count', '100000', '--rate', '50',
                        '--delay', '0')
    t0 = time.monotonic()
    rec = ros2('bag', 'record', '-a', '-o', str(tmp_path / 'all'), '--max-duration', '6',
               timeout=60)
    elapsed = time.monotonic() - t0
    assert rec.returncode == 0, rec.stderr
    assert 6.0 <= elapsed < 30.0
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in metadata(tmp_path / 'all')['topics_with_message_count']}
    assert set(TOPICS) <= set(counts), (counts, pub.log())
    assert all(counts[t] > 50 for t in TOPICS), counts
    again = ros2('bag', 'record', '-a', '-o', str(tmp_path / 'all'), '--max-duration', '1')
    assert again.returncode == 1
    assert f"[ERROR] [ros2bag]: Output folder '{tmp_path / 'all'}' already exists." in \
        again.stderr
    neither = ros2('bag', 'record', '-o', str(tmp_path / 'x'))
    assert neither.returncode == 1 and 'Need to specify at least one option' in neither.stderr


class Listener:
    """Plain rclpy subscriptions in the test process: the k of every message, /clock times."""

    def __init__(self, node):
        from rclpy.qos import QoSProfile, QoSReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Imu, JointState
        from std_msgs.msg import String
        self.seen = {t: [] for t in TOPICS}
        self.clock = []
        best_effort = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.BEST_EFFORT)
        for topic, cls, qos in (('/plain/imu', Imu, best_effort),
                                ('/plain/joints', JointState, 1000),
                                ('/plain/text', String, 1000)):
            node.create_subscription(
                cls, topic, lambda m, t=topic: self.seen[t].append(sequence(m)), qos)
        node.create_subscription(
            Clock, '/clock', lambda m: self.clock.append(
                m.clock.sec * 1_000_000_000 + m.clock.nanosec), best_effort)


@pytest.mark.serial
def test_play_republishes_in_order_with_rate_topics_clock_and_loop(
        start_process, rclpy_node, tmp_path):
    bag = tmp_path / 'flight'
    record_counted(start_process, bag, *TOPICS, count=100)
    meta = metadata(bag)
    start_ns = meta['starting_time']['nanoseconds_since_epoch']
    duration_s = meta['duration']['nanoseconds'] * 1e-9
    listener = Listener(rclpy_node)
    # all topics at twice the speed, with /clock; --delay 3: with 1 s a clean clone's run (the
    # machine shared with another test run) missed the first 63 of 100 /plain/imu messages,
    # published before this process's reader had matched the new player (2026-12-21)
    play = ros2_popen('bag', 'play', str(bag), '-r', '2', '--clock', '20', '--delay', '3')
    assert spin_until(rclpy_node, lambda: play.poll() is not None, timeout=60), 'play hung'
    spin_until(rclpy_node, lambda: False, timeout=0.5)
    assert play.returncode == 0, play.communicate()
    for topic in TOPICS:
        assert listener.seen[topic] == list(range(1, 101)), topic
    assert listener.clock == sorted(listener.clock)
    assert len(listener.clock) >= 0.5 * 20 * duration_s / 2
    assert start_ns <= listener.clock[0] < start_ns + 0.2e9
    assert listener.clock[-1] >= start_ns + 0.8 * duration_s * 1e9
    # only --topics, and the time the play takes follows --rate (bag of ~2 s)
    for topic in TOPICS:
        listener.seen[topic].clear()
    t0 = time.monotonic()
    # --delay: a fresh player on a loaded machine may see this process's endpoints well after
    # the process itself (its own wait ends on a quiet graph); the bag here lasts 0.5 s
    only = ros2_popen('bag', 'play', str(bag), '--topics', '/plain/text', '-r', '4',
                      '--delay', '2')
    assert spin_until(rclpy_node, lambda: only.poll() is not None, timeout=60), 'play hung'
    elapsed = time.monotonic() - t0
    spin_until(rclpy_node, lambda: len(listener.seen['/plain/text']) >= 100, timeout=2)
    assert only.returncode == 0, only.communicate()
    assert listener.seen['/plain/text'] == list(range(1, 101))
    assert listener.seen['/plain/imu'] == [] and listener.seen['/plain/joints'] == []
    assert elapsed < duration_s + 10.0
    # --loop starts over at the end, until Ctrl-C
    listener.seen['/plain/text'].clear()
    loop = ros2_popen('bag', 'play', str(bag), '--topics', '/plain/text', '-r', '4', '--loop',
                      '--delay', '2')
    assert spin_until(rclpy_node, lambda: len(listener.seen['/plain/text']) > 250, timeout=60)
    loop.send_signal(signal.SIGINT)
    try:
        loop.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        loop.kill()                       # never leave a player on the test domain
        loop.communicate()
        raise AssertionError('ros2 bag play --loop did not stop on SIGINT')
    assert listener.seen['/plain/text'][:200] == list(range(1, 101)) * 2
