"""`ros2 topic echo`: print the messages of a topic as YAML blocks separated by `---`."""
from ros2cli_lite.graph import add_spin_time_argument
from ros2cli_lite.graph import CliNode
from ros2cli_lite.graph import DEFAULT_WAIT_S
from ros2cli_lite.interfaces import CliError
from ros2cli_lite.interfaces import get_message
from ros2cli_lite.interfaces import message_to_yaml
from ros2cli_lite.qos import add_qos_arguments
from ros2cli_lite.qos import choose_qos
from ros2cli_lite.topic_types import wait_for_topic_type

DEFAULT_TRUNCATE_LENGTH = 128


def _unsigned_int(text):
    import argparse
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError('value must be non-negative integer')
    return value


def add_verb(verbs):
    """Add `ros2 topic echo [options] <topic> [type]`."""
    echo = verbs.add_parser('echo', help='Output messages from a topic')
    add_spin_time_argument(echo)
    echo.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    echo.add_argument(
        'message_type', nargs='?', help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    add_qos_arguments(echo, 'subscribe', 'sensor_data')
    echo.add_argument(
        '--field', default=None,
        help="Echo a selected field of a message. Use '.' to select sub-fields.")
    echo.add_argument(
        '--full-length', '-f', action='store_true',
        help="Output all elements for arrays, bytes, and string with a length > "
             "'--truncate-length'")
    echo.add_argument(
        '--truncate-length', '-l', type=_unsigned_int, default=DEFAULT_TRUNCATE_LENGTH,
        help='The length to truncate arrays, bytes, and string to (default: %(default)s)')
    echo.add_argument(
        '--flow-style', action='store_true', help='Print collections in the flow style')
    echo.add_argument(
        '--once', action='store_true', help='Print the first message received and then exit.')
    echo.add_argument(
        '--timeout', metavar='N', type=float, default=None,
        help='Set a timeout in seconds for waiting')
    echo.set_defaults(_main=main)


def _select(msg, field):
    for name in field:
        try:
            msg = getattr(msg, name)
        except AttributeError as ex:
            raise CliError(f"Invalid field '{'.'.join(field)}': {ex}")
    return msg


def _resolve_type(cli, args):
    wait_s = DEFAULT_WAIT_S if args.message_type is None else min(args.spin_time, DEFAULT_WAIT_S)
    found = wait_for_topic_type(cli, args.topic_name, wait_s)
    type_name = args.message_type or found
    if type_name is None:
        print(f'WARNING: topic [{args.topic_name}] does not appear to be published yet')
        raise CliError('Could not determine the type for the passed topic')
    return get_message(type_name)


def main(args):
    """Subscribe (QoS matched to the publishers) and print each message until done."""
    field = None
    if args.field is not None:
        field = [f for f in args.field.split('.') if f]
        if not field:
            return f"Invalid field value '{args.field}'"
    truncate = None if args.full_length else args.truncate_length
    received = []

    def callback(msg):
        sub = _select(msg, field) if field else msg
        if hasattr(sub, 'get_fields_and_field_types'):
            print(message_to_yaml(sub, truncate, args.flow_style), end='---\n')
        else:
            print(sub, end='\n---\n')
        received.append(True)

    with CliNode() as cli:
        msg_class = _resolve_type(cli, args)
        qos = choose_qos(cli.node, cli.expand_topic(args.topic_name), args)
        cli.node.create_subscription(msg_class, args.topic_name, callback, qos)
        timeout_s = float('inf') if args.timeout is None else args.timeout
        cli.wait_until(lambda: args.once and received, timeout_s)
    return 0
