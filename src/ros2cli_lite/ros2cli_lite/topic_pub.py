"""`ros2 topic pub`: publish a message given in YAML, once, N times or at a rate."""
import argparse
import time

from rclpy.duration import Duration
from rclpy.qos import QoSDurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import QoSReliabilityPolicy
from ros2cli_lite.graph import CliNode
from ros2cli_lite.interfaces import get_message
from ros2cli_lite.interfaces import set_message_fields
from ros2cli_lite.qos import add_qos_arguments
from ros2cli_lite.qos import explicit_profile
import yaml


def _positive_float(text):
    value = float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError('value must be positive')
    return value


def _nonnegative_int(text):
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError('value must be non-negative')
    return value


def add_verb(verbs):
    """Add `ros2 topic pub [-r N] [-1 | -t N] [-w N] <topic> <type> [values]`."""
    pub = verbs.add_parser('pub', help='Publish a message to a topic')
    pub.add_argument('topic_name', help="Name of the ROS topic to publish to (e.g. '/chatter')")
    pub.add_argument('message_type', help="Type of the ROS message (e.g. 'std_msgs/String')")
    pub.add_argument(
        'values', nargs='?', default='{}',
        help="Values to fill the message with in YAML format (e.g. 'data: Hello World'), "
             'otherwise the message will be published with default values')
    pub.add_argument('-r', '--rate', metavar='N', type=_positive_float, default=1.0,
                     help='Publishing rate in Hz (default: 1)')
    pub.add_argument('-p', '--print', metavar='N', type=int, default=1,
                     help='Only print every N-th published message (default: 1)')
    once = pub.add_mutually_exclusive_group()
    once.add_argument('-1', '--once', action='store_true', help='Publish one message and exit')
    once.add_argument('-t', '--times', type=_nonnegative_int, default=0,
                      help='Publish this number of times and then exit')
    pub.add_argument(
        '-w', '--wait-matching-subscriptions', type=_nonnegative_int, default=None,
        help='Wait until finding the specified number of matching subscriptions. Defaults to 1 '
             'when using "-1"/"--once"/"--times", otherwise defaults to 0.')
    pub.add_argument('--keep-alive', metavar='N', type=_positive_float, default=0.1,
                     help='Keep publishing node alive for N seconds after the last msg '
                          '(default: 0.1)')
    pub.add_argument('-n', '--node-name', help='Name of the created publishing node')
    add_qos_arguments(pub, 'publish', None)
    pub.set_defaults(_main=main)


ACK_WAIT_S = 5.0


def _profile(args):
    if args.qos_profile is not None:
        return explicit_profile(args)
    profile = QoSProfile(
        reliability=QoSReliabilityPolicy.RELIABLE, durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
        depth=1)
    args.qos_profile = 'system_default'
    overridden = explicit_profile(args)
    for policy in ('reliability', 'durability', 'history'):
        if getattr(args, f'qos_{policy}') is not None:
            setattr(profile, policy, getattr(overridden, policy))
    if args.qos_depth is not None and args.qos_depth >= 0:
        profile.depth = args.qos_depth
    return profile


def main(args):
    """Publish the message and print 'publishing #n: <repr>' for every --print-th one."""
    msg_class = get_message(args.message_type)
    values = yaml.safe_load(args.values)
    if not isinstance(values, dict):
        return 'The passed value needs to be a dictionary in YAML format'
    times = 1 if args.once else args.times
    wait_for = args.wait_matching_subscriptions
    wait_for = int(times != 0) if wait_for is None else wait_for
    with CliNode(args.node_name) as cli:
        pub = cli.node.create_publisher(msg_class, args.topic_name, _profile(args))
        ticks = 0
        while cli.ok() and pub.get_subscription_count() < wait_for:
            if ticks % 10 == 0:
                print(f'Waiting for at least {wait_for} matching subscription(s)...')
            ticks += 1
            time.sleep(0.1)
        msg, stamp_setters = msg_class(), []
        try:
            set_message_fields(msg, values, stamp_setters)
        except Exception as e:
            return f'Failed to populate field: {e}'
        print('publisher: beginning loop')
        count = 0

        def publish():
            nonlocal count
            stamp = cli.node.get_clock().now().to_msg()
            for setter in stamp_setters:
                setter(stamp)
            count += 1
            if args.print and count % args.print == 0:
                print('publishing #%d: %r\n' % (count, msg))
            pub.publish(msg)

        publish()
        if times != 1:
            cli.node.create_timer(1.0 / args.rate, publish)
            while cli.ok() and (times == 0 or count < times):
                cli.spin_once(0.1)
        # A subscription the publisher has matched may not have matched the publisher yet
        # (Fast DDS matches the two sides at different times): exiting after --keep-alive
        # alone can lose the message, so a reliable publisher first waits for the matched
        # subscriptions to acknowledge it (at most ACK_WAIT_S).
        if pub.qos_profile.reliability == QoSReliabilityPolicy.RELIABLE:
            pub.wait_for_all_acked(Duration(seconds=ACK_WAIT_S))
        time.sleep(args.keep_alive)
    return 0
