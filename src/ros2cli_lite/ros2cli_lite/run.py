"""
Run a package specific executable.

The executable is found exactly as ros2cli finds it: the package prefix from the ament index,
then an executable file named `<exe>` under `<prefix>/lib/<package>`.
"""
import argparse
import os
import shlex

from ament_index_python.packages import get_package_prefix
from ament_index_python.packages import PackageNotFoundError
from ros2cli_lite.interfaces import CliError


def add_arguments(parser):
    """Add `ros2 run [--prefix P] <package> <executable> [argv ...]`."""
    parser.add_argument(
        '--prefix',
        help='Prefix command, which should go before the executable. Command must be wrapped '
             "in quotes if it contains spaces (e.g. --prefix 'gdb -ex run --args').")
    parser.add_argument('package_name', help='Name of the ROS package')
    parser.add_argument('executable_name', help='Name of the executable')
    parser.add_argument(
        'argv', nargs=argparse.REMAINDER, help='Pass arbitrary arguments to the executable')
    parser.set_defaults(_main=main)


def executable_paths(package_name):
    """Return the executable files under `<prefix>/lib/<package_name>`, dot-dirs skipped."""
    try:
        prefix = get_package_prefix(package_name)
    except (PackageNotFoundError, ValueError):
        raise CliError(f"Package '{package_name}' not found")
    paths = []
    for dirpath, dirnames, filenames in os.walk(os.path.join(prefix, 'lib', package_name)):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith('.'))
        for filename in sorted(filenames):
            path = os.path.join(dirpath, filename)
            if os.access(path, os.X_OK):
                paths.append(path)
    return paths


def executable_path(package_name, executable_name):
    """Return the one executable named `executable_name` of the package, or None."""
    matches = [
        p for p in executable_paths(package_name) if os.path.basename(p) == executable_name]
    if len(matches) > 1:
        raise CliError('Multiple executables found:' + ''.join(f'\n- {p}' for p in matches))
    return matches[0] if matches else None


def main(args):
    """Replace this process by the executable, passing `argv` through (--ros-args included)."""
    path = executable_path(args.package_name, args.executable_name)
    if path is None:
        return 'No executable found'
    cmd = (shlex.split(args.prefix) if args.prefix else []) + [path] + args.argv
    os.execvp(cmd[0], cmd)
