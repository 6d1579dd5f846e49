"""
`ros2 bag play`: republish a bag's messages (their CDR bytes) with the recorded timing.

As rosbag2's player: one publisher per topic, with the QoS the recorded publishers offered
(reliability and durability when they all agreed); message k goes out at
start + (log_time_k - bag start) / --rate; --loop starts over at the end; --clock [Hz]
publishes /clock (rosgraph_msgs/Clock, the bag's time) so nodes with use_sim_time follow it.
"""
import argparse
from pathlib import Path
import signal
import time

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from ros2cli_lite.bag_info import existing_bag
from ros2cli_lite.bag_storage import error_text
from ros2cli_lite.bag_storage import log
from ros2cli_lite.bag_storage import playback_qos
from ros2cli_lite.graph import CliNode
from ros2cli_lite.interfaces import CliError
from ros2cli_lite.interfaces import get_message

LOGGER = 'rosbag2_player'
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
# At most this long, publishers get to be matched by the subscribers already running before
# the first message: rosbag2 publishes at once, but a fresh Fast DDS participant here needs
# ~0.02-3 s to see the others, and what it publishes before is lost to them.
DISCOVERY_WAIT_S = 5.0


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text} is not the valid type (float)')
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f'{text} is not in the valid range (> 0.0)')
    return value


def _not_negative_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text} is not the valid type (float)')
    if value < 0.0:
        raise argparse.ArgumentTypeError(f'Value {text} is less than zero.')
    return value


def add_verb(verbs):
    """Add `ros2 bag play <bag> [-r RATE] [-l] [--topics ...] [--clock [HZ]] [-d S]`."""
    play = verbs.add_parser('play', help='Play back ROS data from a bag')
    play.add_argument('bag_path', type=existing_bag, help='Bag to open')
    play.add_argument(
        '-s', '--storage', default='', choices=['', 'mcap', 'sqlite3'],
        help='Storage implementation of bag. By default attempts to detect automatically.')
    play.add_argument(
        '-r', '--rate', type=_positive_float, default=1.0,
        help='rate at which to play back messages. Valid range > 0.0.')
    play.add_argument(
        '--topics', type=str, default=[], metavar='topic', nargs='+',
        help='Space-delimited list of topics to play.')
    play.add_argument(
        '-l', '--loop', action='store_true',
        help='enables loop playback when playing a bagfile: it starts back at the beginning '
             'on reaching the end and plays indefinitely.')
    play.add_argument(
        '--clock', type=_positive_float, nargs='?', const=40, default=0,
        help='Publish to /clock at a specific frequency in Hz, to act as a ROS Time Source. '
             'Value must be positive. Defaults to not publishing.')
    play.add_argument(
        '-d', '--delay', type=_not_negative_float, default=0.0,
        help='Sleep duration before play (each loop), in seconds. Negative durations invalid.')
    play.add_argument(
        '--wait-for-subscribers', type=_not_negative_float, default=DISCOVERY_WAIT_S,
        metavar='S',
        help='Wait at most this long [s] for the running subscribers of the played topics to '
             'be matched before the first message (not in ros2bag; default: %(default)s).')
    play.set_defaults(_main=main)


class Player:
    """The publishers of one playback and the bag's messages, in log-time order."""

    def __init__(self, cli, reader, topics):
        self.cli = cli
        self.publishers = {}
        wanted = set(cli.expand_topic(t) for t in topics) if topics else None
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for connection in connections:
            if connection.topic in self.publishers:
                continue
            msg_class = get_message(connection.msgtype)
            qos = playback_qos(connection.ext.offered_qos_profiles)
            self.publishers[connection.topic] = cli.node.create_publisher(
                msg_class, connection.topic, qos)
        self.reader = reader
        self.connections = connections
        self.start_ns = reader.start_time if reader.message_count else 0
        self.clock_pub = None

    def enable_clock(self):
        """Publish /clock from now on."""
        from rosgraph_msgs.msg import Clock
        self.clock_pub = self.cli.node.create_publisher(Clock, '/clock', CLOCK_QOS)

    def publish_clock(self, bag_ns):
        """Publish /clock = `bag_ns` [ns]."""
        from rosgraph_msgs.msg import Clock
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def play_once(self, rate, clock_hz):
        """Publish every message at its time (scaled by `rate`); False if interrupted."""
        wall0 = time.monotonic()
        clock_period = 1.0 / clock_hz if clock_hz else None
        next_clock = wall0
        # Read as it plays (rosbag2's read-ahead queue): a long flight need not fit in memory.
        for connection, log_ns, data in self.reader.messages(connections=self.connections):
            topic = connection.topic
            due = wall0 + (log_ns - self.start_ns) * 1e-9 / rate
            while True:
                now = time.monotonic()
                if clock_period is not None and next_clock <= min(now, due):
                    self.publish_clock(self.start_ns + round((next_clock - wall0) * rate * 1e9))
                    next_clock += clock_period
                    continue
                if now >= due:
                    break
                wake = due if clock_period is None else min(due, next_clock)
                time.sleep(min(wake - now, 0.05))
                if not self.cli.ok():
                    return False
            self.publishers[topic].publish(bytes(data))
        return self.cli.ok()

    def wait_for_subscribers(self, timeout_s, quiet_s=1.0):
        """
        Spin until the subscribers of the played topics are matched, at most `timeout_s` [s].

        Discovery is done once the graph seen (nodes, topics, matched subscriptions) has not
        changed for `quiet_s` after another node appeared, and every subscription discovered on
        a played topic is matched.
        """
        node = self.cli.node

        def signature():
            return (self.cli.graph_signature(),
                    tuple(p.get_subscription_count() for p in self.publishers.values()))

        def matched():
            return all(pub.get_subscription_count() >= len(
                node.get_subscriptions_info_by_topic(topic))
                for topic, pub in self.publishers.items())

        deadline = time.monotonic() + timeout_s
        last, since = signature(), time.monotonic()
        while self.cli.ok() and time.monotonic() < deadline:
            self.cli.spin_once(0.05)
            now_sig, now = signature(), time.monotonic()
            if now_sig != last:
                last, since = now_sig, now
            elif self.cli._sees_others() and now - since >= quiet_s and matched():
                return

    def wait_acked(self, timeout_s=2.0):
        """Give reliable subscribers the time to receive the last messages [s]."""
        for publisher in self.publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=timeout_s))


def _stop_on_sigterm():
    def handler(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


def main(args):
    """Play the bag once (or until Ctrl-C with --loop); return 0."""
    _stop_on_sigterm()
    try:
        reader = Reader(Path(args.bag_path))
        reader.open()
    except ReaderError as exc:
        return error_text(f"Could not read bag '{args.bag_path}': {exc}")
    try:
        with CliNode('rosbag2_player') as cli:
            # after rclpy.init: Ctrl-C raises at once instead of only shutting the context down
            signal.signal(signal.SIGINT, signal.getsignal(signal.SIGTERM))
            log('INFO', 'rosbag2_storage', f"Opened database '{args.bag_path}' for READ_ONLY.")
            try:
                player = Player(cli, reader, args.topics)
            except CliError as exc:
                return error_text(str(exc))
            _play(cli, player, args)
    except KeyboardInterrupt:
        pass
    finally:
        reader.close()
    return 0


def _play(cli, player, args):
    try:
        if args.clock:
            player.enable_clock()
        log('INFO', LOGGER, f'Set rate to {args.rate:g}')
        log('INFO', LOGGER, 'Playback until timestamp: -1')
        player.wait_for_subscribers(args.wait_for_subscribers)
        while True:
            if args.delay:
                log('INFO', LOGGER, f'Sleep {int(args.delay * 1e9)} ns')
                time.sleep(args.delay)
            if not player.play_once(args.rate, args.clock) or not args.loop:
                break
        # Reliable samples still in the writers' queues reach their readers before the
        # participant goes away.
        player.wait_acked()
    except KeyboardInterrupt:
        log('INFO', LOGGER, 'Stopping playback.')
