"""
Various node related sub-commands.

`ros2 node list` and `ros2 node info <node>`, printed as ros2cli prints them.
"""
import sys

from ros2cli_lite.graph import absolute_node_name
from ros2cli_lite.graph import add_spin_time_argument
from ros2cli_lite.graph import open_graph
from ros2cli_lite.graph import topic_or_service_is_hidden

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
    with open_graph(args) as cli:
        cli.discover(args.spin_time)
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
    """
    Print the subscribers, publishers, services and actions of one node.

    A warm daemon that knows the node answers at once; otherwise wait (at most --spin-time)
    for the node, then until its endpoints stop changing.
    """
    wanted = absolute_node_name(args.node_name)
    with open_graph(args) as cli:
        warm = cli.is_warm(args.spin_time)
        if not (warm and cli.find_node(wanted, True)):
            # A fresh view (or a node that may be starting): wait for it, then for its endpoints.
            cli.wait_until(lambda: cli.find_node(wanted, True) is not None, args.spin_time)
        target = cli.find_node(wanted, include_hidden=True)
        if target is None:
            return f"Unable to find node '{args.node_name}'"
        key = (target.name, target.namespace)
        if not warm:
            cli.settle(args.spin_time, lambda: tuple(
                tuple(sorted((n, tuple(t)) for n, t in found))
                for _, found in cli.node_endpoints(*key)[:4]))
        found = cli.node_endpoints(*key)
    print(wanted)
    for title, names_and_types in found:
        _print_section(title, names_and_types, args.include_hidden)
    return 0
