"""
Various node related sub-commands.

`ros2 node list` and `ros2 node info <node>`, printed as ros2cli prints them.
"""
import sys

from rclpy.action.graph import get_action_client_names_and_types_by_node
from rclpy.action.graph import get_action_server_names_and_types_by_node
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from ros2cli_lite.graph import absolute_node_name
from ros2cli_lite.graph import add_spin_time_argument
from ros2cli_lite.graph import CliNode

DUPLICATE_WARNING = (
    'WARNING: Be aware that there are nodes in the graph that share an exact name, which can '
    'have unintended side effects.')


def add_arguments(parser):
    """Add the `list` and `info` verbs."""
    verbs = parser.add_subparsers(
        title='Commands', dest='_verb',
        metavar='Call `ros2 node <command> -h` for more detailed usage.')
    lst = verbs.add_parser('list', help='Output a list of available nodes')
    add_spin_time_argument(lst)
    lst.add_argument('-a', '--all', action='store_true', help='Display all nodes even hidden ones')
    lst.add_argument(
        '-c', '--count-nodes', '--count', action='store_true',
        help='Only display the number of nodes discovered')
    lst.set_defaults(_main=list_main)
    info = verbs.add_parser('info', help='Output information about a node')
    add_spin_time_argument(info)
    info.add_argument('node_name', help='Fully qualified node name to request information')
    info.add_argument(
        '--include-hidden', action='store_true',
        help='Display hidden topics, services, and actions as well')
    info.set_defaults(_main=info_main)


def list_main(args):
    """Print the full name of every node, sorted, one per line."""
    with CliNode() as cli:
        cli.spin_for(args.spin_time)
        names = sorted(n.full_name for n in cli.node_names(include_hidden=args.all))
    if args.count_nodes:
        print(len(names))
        return 0
    if len(set(names)) != len(names):
        print(DUPLICATE_WARNING, file=sys.stderr)
    if names:
        print(*names, sep='\n')
    return 0


def _print_section(title, names_and_types, include_hidden):
    print(f'  {title}:')
    shown = [
        f'    {name}: {", ".join(types)}' for name, types in sorted(names_and_types)
        if include_hidden or not topic_or_service_is_hidden(name)]
    print(*shown, sep='\n')


def info_main(args):
    """Print the subscribers, publishers, services and actions of one node."""
    wanted = absolute_node_name(args.node_name)
    with CliNode() as cli:
        cli.wait_until(lambda: cli.find_node(wanted, True) is not None, args.spin_time)
        target = cli.find_node(wanted, include_hidden=True)
        if target is None:
            return f"Unable to find node '{args.node_name}'"
        node, key = cli.node, (target.name, target.namespace)
        sections = [
            ('Subscribers', node.get_subscriber_names_and_types_by_node),
            ('Publishers', node.get_publisher_names_and_types_by_node),
            ('Service Servers', node.get_service_names_and_types_by_node),
            ('Service Clients', node.get_client_names_and_types_by_node),
        ]
        cli.settle(args.spin_time, lambda: tuple(
            tuple(sorted((n, tuple(t)) for n, t in getter(*key))) for _, getter in sections))
        found = [(title, getter(*key)) for title, getter in sections]
        found.append(('Action Servers', get_action_server_names_and_types_by_node(node, *key)))
        found.append(('Action Clients', get_action_client_names_and_types_by_node(node, *key)))
    print(wanted)
    for title, names_and_types in found:
        _print_section(title, names_and_types, args.include_hidden)
    return 0
