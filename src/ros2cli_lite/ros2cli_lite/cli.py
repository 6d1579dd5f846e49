"""
Entry point of the `ros2` command: the command/verb parser and ros2cli's exit-code rules.

A verb returns None or 0 (success), an int (exit code), or a string (an error: printed on
stderr, exit code 1). Argument errors are argparse's (exit code 2); Ctrl-C exits with 2 (SIGINT),
as ros2cli does. A reader that closes the pipe (`ros2 node info /n | head`) ends the verb
quietly with exit code 0: the reader had what it wanted, so there is no traceback.
"""
import argparse
import importlib
import os
import signal
import sys

from ros2cli_lite.errors import CliError

COMMANDS = ('bag', 'daemon', 'node', 'param', 'run', 'service', 'topic')
"""The commands; each is the module ros2cli_lite.<name>, imported only when it is used."""


def build_parser(argv=None):
    """
    Return the `ros2` parser with one sub-parser per command (each with its verbs).

    With `argv` naming a command, only that command's module is imported (the others get a
    bare sub-parser): importing them all (rosbags, numpy, rclpy) took a warm `ros2 node list`
    about 1 s.
    """
    parser = argparse.ArgumentParser(
        prog='ros2', description='ros2 is an extensible command-line tool for ROS 2.',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(
        title='Commands', metavar='Call `ros2 <command> -h` for more detailed usage.',
        dest='_command')
    given = next((a for a in argv or () if not a.startswith('-')), None)
    for name in COMMANDS:
        if given in COMMANDS and name != given:
            commands.add_parser(name)
            continue
        module = importlib.import_module(f'ros2cli_lite.{name}')
        summary = module.__doc__.strip().splitlines()[0]
        sub = commands.add_parser(
            name, help=summary.rstrip('.'), description=summary,
            formatter_class=argparse.RawDescriptionHelpFormatter)
        sub.set_defaults(_parser=sub)
        module.add_arguments(sub)
    return parser


def main(argv=None):
    """Run `ros2 <command> [<verb>] ...` with `argv` (default: sys.argv[1:]); return the code."""
    # ros2cli's default: line-buffered stdout, so piped output arrives line by line.
    sys.stdout.reconfigure(line_buffering=True)
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if args._command is None:
        parser.print_help()
        return 0
    handler = getattr(args, '_main', None)
    if handler is None:
        args._parser.print_help()
        return 0
    try:
        rc = handler(args)
    except BrokenPipeError:
        _silence_stdout()
        return 0
    except KeyboardInterrupt:
        rc = int(signal.SIGINT)
    except CliError as e:
        rc = str(e)
    if isinstance(rc, str):
        print(rc, file=sys.stderr)
        return 1
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    return rc or 0


def _silence_stdout():
    """Point stdout at /dev/null: the interpreter's last flush must not hit the closed pipe."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
