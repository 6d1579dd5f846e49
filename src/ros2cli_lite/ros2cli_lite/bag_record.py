"""
`ros2 bag record`: subscribe to topics and write what arrives into an MCAP rosbag2.

As rosbag2's recorder: topics are subscribed (raw CDR, no conversion) once they have a
publisher, with a QoS adapted to the publishers' offers, which are stored in the bag as
`offered_qos_profiles`; discovery goes on every --polling-interval until every requested topic
is subscribed (with -a: for the whole recording); each message is stored with its receive time
(the system clock), cut to the message's own length (TypeLibrary.trimmer). Ctrl-C, SIGTERM or
--max-duration stop it and close the bag (metadata.yaml written), so nothing received is lost.
"""
import datetime
from pathlib import Path
import signal
import time

from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer
from ros2cli_lite.bag_storage import error_text
from ros2cli_lite.bag_storage import log
from ros2cli_lite.bag_storage import qos_to_bag
from ros2cli_lite.bag_storage import subscription_qos
from ros2cli_lite.bag_storage import TypeLibrary
from ros2cli_lite.graph import CliNode
from ros2cli_lite.interfaces import CliError
from ros2cli_lite.interfaces import get_message

LOGGER = 'rosbag2_recorder'
# Deeper than rosbag2's 10: this recorder is Python, and a burst (a lockstep graph, a busy
# machine) must wait in the queue instead of being dropped by a best-effort reader.
RECORD_DEPTH = 1000


def add_verb(verbs):
    """Add `ros2 bag record [-o NAME] (-a | topics...) [--max-duration S] ...`."""
    rec = verbs.add_parser('record', help='Record ROS data to a bag')
    rec.add_argument(
        '-o', '--output',
        help='Destination of the bagfile to create, defaults to a timestamped folder in the '
             'current directory.')
    rec.add_argument(
        '-s', '--storage', default='mcap', choices=['mcap'],
        help="Storage identifier to be used, defaults to '%(default)s'.")
    rec.add_argument(
        'topics_positional', type=str, default=[], metavar='[Topic ...]', nargs='*',
        help='Space-delimited list of topics to record.')
    rec.add_argument(
        '--topics', type=str, default=[], metavar='Topic', nargs='+',
        help='Space-delimited list of topics to record.')
    rec.add_argument(
        '-a', '--all', action='store_true', help='Record all topics and services.')
    rec.add_argument(
        '--all-topics', action='store_true', help='Record all topics.')
    rec.add_argument(
        '--include-hidden-topics', action='store_true',
        help='Record also hidden topics (topics starting with an underscore).')
    rec.add_argument(
        '-p', '--polling-interval', type=int, default=100,
        help='Time in ms to wait between querying available topics for recording.')
    rec.add_argument(
        '--max-duration', type=float, default=None, metavar='SECONDS',
        help='Stop recording after this many seconds (default: until Ctrl-C).')
    rec.set_defaults(_main=main)


class Recorder:
    """The subscriptions of one recording and the bag they write to."""

    def __init__(self, cli, writer, wanted, include_hidden):
        self.cli = cli
        self.writer = writer
        self.wanted = wanted                # None: every topic
        self.include_hidden = include_hidden
        self.types = TypeLibrary()
        self.connections = {}
        self.skipped = set()
        self.counts = {}

    def done_discovering(self):
        """Return True once every requested topic is subscribed (never with -a)."""
        return self.wanted is not None and set(self.connections) >= set(self.wanted)

    def discover(self):
        """Subscribe to every wanted topic that has a publisher and no subscription yet."""
        node = self.cli.node
        for name, types in node.get_topic_names_and_types():
            if name in self.connections or name in self.skipped:
                continue
            if self.wanted is not None and name not in self.wanted:
                continue
            if self.wanted is None and not self.include_hidden and \
                    topic_or_service_is_hidden(name):
                continue
            offers = [i.qos_profile for i in node.get_publishers_info_by_topic(name)]
            if not offers:
                continue
            self._subscribe(name, types, offers)

    def _subscribe(self, name, types, offers):
        if len(types) != 1:
            log('WARN', LOGGER, f"Topic '{name}' has several types ({', '.join(types)}): "
                'not recorded.')
            self.skipped.add(name)
            return
        msgtype = types[0]
        try:
            msgdef, digest = self.types.msgdef(msgtype)
            msg_class = get_message(msgtype)
        except CliError as exc:
            log('WARN', LOGGER, f"Topic '{name}': {exc}. Not recorded.")
            self.skipped.add(name)
            return
        connection = self.writer.add_connection(
            name, msgtype, msgdef=msgdef, rihs01=digest,
            offered_qos_profiles=[qos_to_bag(o) for o in offers])
        self.connections[name] = connection
        self.counts[name] = 0
        trim = self.types.trimmer(msgtype)

        def store(data, connection=connection, name=name):
            self.writer.write(connection, time.time_ns(), trim(data))
            self.counts[name] += 1

        self.cli.node.create_subscription(
            msg_class, name, store, subscription_qos(offers, RECORD_DEPTH), raw=True)
        log('INFO', LOGGER, f"Subscribed to topic '{name}'")


def _requested(args, cli):
    topics = list(args.topics_positional) + list(args.topics)
    if args.all or args.all_topics:
        return None
    return sorted({cli.expand_topic(t) for t in topics})


def _stop_on_sigterm():
    def handler(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


def main(args):
    """Record until Ctrl-C, SIGTERM or --max-duration; return 0 once the bag is closed."""
    if not (args.all or args.all_topics or args.topics_positional or args.topics):
        return error_text('Need to specify at least one option out of --all, --all-topics, '
                          '--topics or a list of topics')
    if args.max_duration is not None and args.max_duration <= 0:
        return error_text('--max-duration must be positive (seconds).')
    uri = Path(args.output or datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S'))
    if uri.exists():
        return error_text(f"Output folder '{uri}' already exists.")
    _stop_on_sigterm()
    writer = Writer(uri, version=9, storage_plugin=StoragePlugin.MCAP)
    with CliNode('rosbag2_recorder') as cli:
        # after rclpy.init: Ctrl-C raises at once instead of only shutting the context down
        signal.signal(signal.SIGINT, signal.getsignal(signal.SIGTERM))
        writer.open()
        log('INFO', 'rosbag2_storage',
            f"Opened database '{uri / (uri.name + '.mcap')}' for READ_WRITE.")
        recorder = Recorder(cli, writer, _requested(args, cli), args.include_hidden_topics)
        try:
            _record(cli, recorder, args)
        except KeyboardInterrupt:
            pass
        finally:
            log('INFO', LOGGER, 'Pausing recording.')
            writer.close()
            log('INFO', LOGGER, 'Recording stopped')
    return 0


def _events_executor(cli):
    """
    Move the recorder's node to rclpy's EventsExecutor and return a spin_once for it.

    The SingleThreadedExecutor rebuilds its wait set on every spin_once: per message that is
    ~2/3 of the recorder's CPU time. Falls back to the CLI node's executor where rclpy has no
    EventsExecutor.
    """
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return cli.spin_once
    cli.executor.remove_node(cli.node)
    executor = EventsExecutor(context=cli.context)
    executor.add_node(cli.node)
    return lambda timeout_s: executor.spin_once(timeout_sec=timeout_s)


def _record(cli, recorder, args):
    spin_once = _events_executor(cli)
    log('INFO', LOGGER, 'Listening for topics...')
    recorder.discover()
    log('INFO', LOGGER, 'Recording...')
    start = time.monotonic()
    end = float('inf') if args.max_duration is None else start + args.max_duration
    poll_s = max(args.polling_interval, 1) / 1000.0
    next_poll = start + poll_s
    discovering = not recorder.done_discovering()
    if not discovering:
        log('INFO', LOGGER, 'All requested topics are subscribed. Stopping discovery...')
    while cli.ok():
        now = time.monotonic()
        if now >= end:
            return
        spin_once(min(0.05, max(0.0, end - now)))
        if discovering and time.monotonic() >= next_poll:
            next_poll += poll_s
            recorder.discover()
            if recorder.done_discovering():
                discovering = False
                log('INFO', LOGGER,
                    'All requested topics are subscribed. Stopping discovery...')
