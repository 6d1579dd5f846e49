"""
Benchmarks of the `ros2` command (ros2cli_lite) as a user runs it, against a foreign rclpy node.

Figures:
- ros2_cli_param_set_ms: median wall time of one whole `ros2 param set /foreign_node gain V`
  process (start, discovery, SetParameters round trip, exit).
- ros2_cli_echo_first_message_ms: median time from starting `ros2 topic echo --once
  /foreign/vector` to its first line of output (the node publishes at 20 Hz).
- ros2_cli_node_list_no_daemon_ms, ros2_cli_node_list_daemon_ms: median wall time of one
  whole `ros2 node list` process with --no-daemon (a node of its own, the 3.5 s discovery spin)
  and through the warm graph daemon, the two run interleaved (same load); each run's output
  must list /foreign_node. ros2_cli_node_list_first_ms: the one call that started the daemon.

The command is the project's `ros2` wrapper (.venv/bin/ros2, which sources scripts/env.sh) when
it exists, else `python -m ros2cli_lite`. Run inside the project environment.
"""
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchlib import emit, figure, parse_args
from quad_attitude_control.ros_domain import loopback_transport

ROOT = Path(__file__).resolve().parents[1]
FOREIGN = ROOT / 'test' / 'foreign_node.py'
WRAPPER = ROOT / '.venv' / 'bin' / 'ros2'


def ros2_command():
    """Return the argv prefix a user's `ros2` runs here."""
    if WRAPPER.exists():
        return [str(WRAPPER)]
    return [sys.executable, '-m', 'ros2cli_lite']


def wait_for_foreign(timeout_s=30.0):
    """Poll `ros2 param get` until the foreign node answers; raise if it never does."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        probe = subprocess.run(
            ros2_command() + ['param', 'get', '/foreign_node', 'gain'], capture_output=True,
            text=True, timeout=60)
        if probe.returncode == 0:
            return
    raise RuntimeError('The foreign node did not answer within %.0f s.' % timeout_s)


def time_param_set(runs):
    """Return the wall times [ms] of `runs` whole `ros2 param set` processes."""
    times = []
    for i in range(runs):
        start = time.perf_counter()
        done = subprocess.run(
            ros2_command() + ['param', 'set', '/foreign_node', 'gain', str(1.0 + 0.1 * i)],
            capture_output=True, text=True, timeout=60)
        times.append((time.perf_counter() - start) * 1e3)
        if done.stdout != 'Set parameter successful\n':
            raise RuntimeError(f'param set failed: {done.stdout}{done.stderr}')
    return times


def time_echo_first_message(runs):
    """Return the times [ms] from starting `ros2 topic echo --once` to its first output line."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        proc = subprocess.Popen(
            ros2_command() + ['topic', 'echo', '--once', '/foreign/vector'],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        first = proc.stdout.readline()
        times.append((time.perf_counter() - start) * 1e3)
        rest, err = proc.communicate(timeout=60)
        if not first.startswith('header:') or proc.returncode != 0:
            raise RuntimeError(f'echo failed: {first}{rest}{err}')
    return times


def time_node_list(*options):
    """Return the wall time [ms] of one `ros2 node list` process; raise if it missed the node."""
    start = time.perf_counter()
    done = subprocess.run(
        ros2_command() + ['node', 'list', *options], capture_output=True, text=True, timeout=60)
    elapsed_ms = (time.perf_counter() - start) * 1e3
    if '/foreign_node' not in done.stdout.splitlines():
        raise RuntimeError(f'node list {options} missed /foreign_node: {done.stdout}{done.stderr}')
    return elapsed_ms


def time_node_lists(runs):
    """Return (first call [ms], [no-daemon ms], [warm daemon ms]), the last two interleaved."""
    subprocess.run(ros2_command() + ['daemon', 'stop'], capture_output=True, timeout=60)
    first_ms = time_node_list()
    plain, daemon = [], []
    for _ in range(runs):
        plain.append(time_node_list('--no-daemon'))
        daemon.append(time_node_list())
    return first_ms, plain, daemon


def main():
    """Start the foreign node on a private ROS domain, time the figures, print and write."""
    from quad_attitude_control.ros_domain import private_domain
    args = parse_args(__doc__.strip().splitlines()[0])
    runs = 10 if args.quick else 20
    os.environ['ROS_DOMAIN_ID'] = private_domain(100, 100)
    loopback_transport(force=True)
    node = subprocess.Popen([sys.executable, str(FOREIGN)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    load_before = os.getloadavg()[0]
    try:
        wait_for_foreign()
        param_ms = time_param_set(runs)
        echo_ms = time_echo_first_message(runs)
        first_ms, plain_ms, daemon_ms = time_node_lists(runs)
    finally:
        subprocess.run(ros2_command() + ['daemon', 'stop'], capture_output=True, timeout=60)
        os.killpg(node.pid, signal.SIGINT)
        node.wait(timeout=10)
    print(f'load average (1 min) {load_before:.2f} at the start, {os.getloadavg()[0]:.2f} at '
          f'the end; node list: first call (starts the daemon) {first_ms:.0f} ms')
    for name, values in (('param set', param_ms), ('echo first message', echo_ms),
                         ('node list --no-daemon', plain_ms), ('node list (daemon)', daemon_ms)):
        print(f'{name}: min {min(values):.0f} ms, median {statistics.median(values):.0f} ms, '
              f'max {max(values):.0f} ms over {len(values)} runs ({" ".join(ros2_command())})')
    emit({
        'ros2_cli_param_set_ms': figure(
            statistics.median(param_ms), 'ms', 'informational (no target in DESIGN)', runs),
        'ros2_cli_echo_first_message_ms': figure(
            statistics.median(echo_ms), 'ms', 'informational (no target in DESIGN)', runs),
        'ros2_cli_node_list_no_daemon_ms': figure(
            statistics.median(plain_ms), 'ms', 'informational (no target in DESIGN)', runs),
        'ros2_cli_node_list_daemon_ms': figure(
            statistics.median(daemon_ms), 'ms', 'informational (no target in DESIGN)', runs),
        'ros2_cli_node_list_first_ms': figure(
            first_ms, 'ms', 'informational (no target in DESIGN)', 1),
    }, args.out)


if __name__ == '__main__':
    main()
