"""
Various topic related sub-commands.

`ros2 topic list [-t]`, `echo`, `hz` and `pub` (the last three in their own modules).
"""
from ros2cli_lite import topic_echo
from ros2cli_lite import topic_hz
from ros2cli_lite import topic_pub
from ros2cli_lite.graph import add_spin_time_argument
from ros2cli_lite.graph import open_graph
# The helper lives below the verbs (topic_types); kept importable from here for callers.
from ros2cli_lite.topic_types import wait_for_topic_type  # noqa: F401


def add_arguments(parser):
    """Add the `list`, `echo`, `hz` and `pub` verbs."""
    verbs = parser.add_subparsers(
        title='Commands', dest='_verb',
        metavar='Call `ros2 topic <command> -h` for more detailed usage.')
    lst = verbs.add_parser('list', help='Output a list of available topics')
    add_spin_time_argument(lst)
    lst.add_argument(
        '-t', '--show-types', action='store_true', help='Additionally show the topic type')
    lst.add_argument(
        '-c', '--count-topics', '--count', action='store_true',
        help='Only display the number of topics discovered')
    lst.add_argument(
        '--include-hidden-topics', '-a', '--all', action='store_true',
        help='Consider hidden topics as well')
    lst.set_defaults(_main=list_main)
    for module in (topic_echo, topic_hz, topic_pub):
        module.add_verb(verbs)


def list_main(args):
    """Print every topic name (and its types with -t), sorted, one per line."""
    with open_graph(args) as cli:
        cli.discover(args.spin_time)
        topics = cli.topic_names_and_types(args.include_hidden_topics)
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in topics:
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0
