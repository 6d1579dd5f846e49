"""`ros2 topic hz`: print the average receiving rate of a topic, about once a second."""
import argparse
import math
import time

from rclpy.qos import qos_profile_sensor_data
from ros2cli_lite.graph import add_spin_time_argument
from ros2cli_lite.graph import CliNode
from ros2cli_lite.interfaces import get_message
from ros2cli_lite.topic_types import wait_for_topic_type

DEFAULT_WINDOW_SIZE = 10000
REPORT_PERIOD_NS = 1_000_000_000


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value <= 0:
        raise argparse.ArgumentTypeError('value must be a positive integer')
    return value


def add_verb(verbs):
    """Add `ros2 topic hz [--window N] [--count N] <topic>`."""
    hz = verbs.add_parser('hz', help='Print the average receiving rate to screen')
    add_spin_time_argument(hz)
    hz.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    hz.add_argument(
        '--window', '-w', dest='window_size', type=_positive_int, default=DEFAULT_WINDOW_SIZE,
        metavar='WINDOW',
        help='window size, in # of messages, for calculating rate (default: %(default)s)')
    hz.add_argument(
        '--wall-time', dest='use_wtime', action='store_true',
        help='calculates rate using wall time (this command always does)')
    hz.add_argument(
        '--count', metavar='N', type=_positive_int, default=None,
        help='exit after printing N rate reports (not in ros2cli)')
    hz.set_defaults(_main=main)


class RateWindow:
    """Intervals between received messages [ns], the last `window_size` of them."""

    def __init__(self, window_size):
        self.window_size = window_size
        self.intervals_ns = []
        self.last_ns = None
        self.last_report_ns = None

    def add(self, stamp_ns):
        """Record a message received at `stamp_ns` [ns]."""
        if self.last_ns is not None and stamp_ns >= self.last_ns:
            self.intervals_ns.append(stamp_ns - self.last_ns)
            del self.intervals_ns[:-self.window_size]
        self.last_ns = stamp_ns

    def report(self):
        """Return ros2cli's report text once a second of messages has passed, else None."""
        if not self.intervals_ns:
            return None
        if self.last_report_ns is None:
            self.last_report_ns = self.last_ns
            return None
        if self.last_ns < self.last_report_ns + REPORT_PERIOD_NS:
            return None
        self.last_report_ns = self.last_ns
        n = len(self.intervals_ns)
        mean = sum(self.intervals_ns) / n
        std = math.sqrt(sum((x - mean) ** 2 for x in self.intervals_ns) / n)
        rate = 1e9 / mean if mean > 0 else 0.0
        return ('average rate: %.3f\n\tmin: %.3fs max: %.3fs std dev: %.5fs window: %s' % (
            rate, min(self.intervals_ns) * 1e-9, max(self.intervals_ns) * 1e-9, std * 1e-9, n))


def main(args):
    """Subscribe without deserialising and print the rate report until Ctrl-C (or --count)."""
    window = RateWindow(args.window_size)
    with CliNode() as cli:
        type_name = wait_for_topic_type(cli, args.topic_name, args.spin_time)
        if type_name is None:
            print(f'WARNING: topic [{args.topic_name}] does not appear to be published yet')
            cli.wait_until(
                lambda: wait_for_topic_type(cli, args.topic_name, 0.0), float('inf'))
            type_name = wait_for_topic_type(cli, args.topic_name, 0.0)
        cli.node.create_subscription(
            get_message(type_name), args.topic_name, lambda _: window.add(time.time_ns()),
            qos_profile_sensor_data,
            raw=True)
        reports = 0
        while cli.ok() and (args.count is None or reports < args.count):
            cli.spin_once(0.1)
            text = window.report()
            if text:
                print(text)
                reports += 1
    return 0
