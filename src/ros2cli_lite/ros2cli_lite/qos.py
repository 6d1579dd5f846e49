"""
The QoS options of the topic verbs and the publisher-matching choice of ros2cli.

With no --qos-* option, a subscription adapts to the publishers it will talk to: reliable only
if every publisher is reliable, transient-local only if every publisher is (so a best-effort
publisher gets a best-effort subscription).
"""
from rclpy.qos import QoSDurabilityPolicy
from rclpy.qos import QoSHistoryPolicy
from rclpy.qos import QoSPresetProfiles
from rclpy.qos import QoSReliabilityPolicy

MIXED_RELIABILITY = (
    'Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. Falling back to '
    'QoSReliabilityPolicy.BEST_EFFORT as it will connect to all publishers')
MIXED_DURABILITY = (
    'Some, but not all, publishers are offering QoSDurabilityPolicy.TRANSIENT_LOCAL. Falling back '
    'to QoSDurabilityPolicy.VOLATILE as it will connect to all publishers')


def add_qos_arguments(parser, entity, default_profile):
    """Add --qos-profile/--qos-depth/--qos-history/--qos-reliability/--qos-durability."""
    parser.add_argument(
        '--qos-profile', choices=QoSPresetProfiles.short_keys(), default=default_profile,
        help=f'Quality of service preset profile to {entity} with (default: {default_profile})')
    parser.add_argument(
        '--qos-depth', metavar='N', type=int,
        help=f'Queue size setting to {entity} with (overrides depth value of --qos-profile)')
    parser.add_argument(
        '--qos-history', choices=QoSHistoryPolicy.short_keys(),
        help=f'History of samples setting to {entity} with (overrides --qos-profile)')
    parser.add_argument(
        '--qos-reliability', choices=QoSReliabilityPolicy.short_keys(),
        help=f'Quality of service reliability setting to {entity} with (overrides --qos-profile)')
    parser.add_argument(
        '--qos-durability', choices=QoSDurabilityPolicy.short_keys(),
        help=f'Quality of service durability setting to {entity} with (overrides --qos-profile)')


def explicit_profile(args):
    """Return the profile named by --qos-profile with every given --qos-* override applied."""
    profile = QoSPresetProfiles.get_from_short_key(args.qos_profile)
    if args.qos_history:
        profile.history = QoSHistoryPolicy.get_from_short_key(args.qos_history)
    if args.qos_reliability:
        profile.reliability = QoSReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_durability:
        profile.durability = QoSDurabilityPolicy.get_from_short_key(args.qos_durability)
    if args.qos_depth is not None and args.qos_depth >= 0:
        profile.depth = args.qos_depth
    elif profile.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL and profile.depth == 0:
        profile.depth = 1
    return profile


def _any_override(args):
    return any(v is not None for v in (
        args.qos_reliability, args.qos_durability, args.qos_depth, args.qos_history))


def choose_qos(node, topic_name, args):
    """Return the subscription profile: the explicit one, or one matching all publishers."""
    if _any_override(args):
        return explicit_profile(args)
    profile = QoSPresetProfiles.get_from_short_key(args.qos_profile)
    publishers = node.get_publishers_info_by_topic(topic_name)
    if not publishers:
        return profile
    reliable = sum(p.qos_profile.reliability == QoSReliabilityPolicy.RELIABLE for p in publishers)
    durable = sum(
        p.qos_profile.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    if reliable == len(publishers):
        profile.reliability = QoSReliabilityPolicy.RELIABLE
    else:
        if reliable:
            print(MIXED_RELIABILITY)
        profile.reliability = QoSReliabilityPolicy.BEST_EFFORT
    if durable == len(publishers):
        profile.durability = QoSDurabilityPolicy.TRANSIENT_LOCAL
    else:
        if durable:
            print(MIXED_DURABILITY)
        profile.durability = QoSDurabilityPolicy.VOLATILE
    return profile
