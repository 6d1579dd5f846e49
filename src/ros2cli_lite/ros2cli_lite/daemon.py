"""
Various daemon related sub-commands.

`ros2 daemon start|stop|status`: the graph daemon of this environment (ROS_DOMAIN_ID and the
discovery settings; see daemon_link), with ros2cli's messages.
"""
from ros2cli_lite import daemon_link


def add_arguments(parser):
    """Add the `start`, `stop` and `status` verbs."""
    verbs = parser.add_subparsers(
        title='Commands', dest='_verb',
        metavar='Call `ros2 daemon <command> -h` for more detailed usage.')
    for name, handler, text in (
            ('start', start_main, 'Start the daemon if it isn\'t running'),
            ('stop', stop_main, 'Stop the daemon if it is running'),
            ('status', status_main, 'Output the status of the daemon')):
        verb = verbs.add_parser(name, help=text)
        verb.set_defaults(_main=handler)


def start_main(args):
    """Start the daemon (and wait until it answers)."""
    if daemon_link.is_running():
        print('The daemon is already running')
        return 0
    try:
        daemon_link.connect_or_spawn().close()
    except daemon_link.DaemonUnavailable as e:
        return f'The daemon could not be started: {e}'
    print('The daemon has been started')
    return 0


def stop_main(args):
    """Stop the daemon (and wait until it has left the graph)."""
    if not daemon_link.stop():
        print('The daemon is not running')
        return 0
    print('The daemon has been stopped')
    return 0


def status_main(args):
    """Say whether the daemon answers; exit code 0 either way, as ros2cli."""
    running = daemon_link.is_running()
    print('The daemon is running' if running else 'The daemon is not running')
    return 0
