"""
Various rosbag related sub-commands.

`ros2 bag record`, `info` and `play` on the rosbags library, MCAP storage.
"""
from ros2cli_lite import bag_info
from ros2cli_lite import bag_play
from ros2cli_lite import bag_record


def add_arguments(parser):
    """Add the `record`, `info` and `play` verbs."""
    verbs = parser.add_subparsers(
        title='Commands', dest='_verb',
        metavar='Call `ros2 bag <command> -h` for more detailed usage.')
    for module in (bag_info, bag_play, bag_record):
        module.add_verb(verbs)
