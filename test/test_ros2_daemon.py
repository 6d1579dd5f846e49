"""
The `ros2` graph daemon (ros2cli_lite.daemon_server) against real node processes.

GIVEN this test process's ROS domain (conftest) WHEN listing verbs run without --no-daemon THEN
one daemon of this domain and discovery setting serves them all, a warm one answers without the
discovery spin, its answers equal a fresh node's (--no-daemon), it sees a node started after it
and drops one that exits, and `ros2 daemon start|stop|status` say what ros2cli says. conftest
stops every daemon of the domain after each test; the daemon exits by itself when idle.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ros2cli_lite import daemon_link
from ros2cli_lite.graph import DEFAULT_SPIN_TIME_S

FOREIGN = Path(__file__).resolve().parent / 'foreign_node.py'


def ros2(*args, env=None, timeout=60):
    """Run `ros2 <args>` as a user would (a new process); return the CompletedProcess."""
    return subprocess.run(
        [sys.executable, '-m', 'ros2cli_lite', *args], capture_output=True, text=True,
        timeout=timeout, env=env)


def timed_ros2(*args):
    """Return (wall time [s], CompletedProcess) of one `ros2 <args>` process."""
    start = time.monotonic()
    done = ros2(*args)
    return time.monotonic() - start, done


def our_daemons():
    """Return the records {pid, key} of the live daemons of this process's domain."""
    domain = os.environ['ROS_DOMAIN_ID']
    return [r for r in daemon_link.running_daemons()
            if json.loads(r['key'])['ROS_DOMAIN_ID'] == domain]


def pid_alive(pid):
    """Return True if process `pid` exists (and is not a zombie)."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().split(')')[-1].split()[0] != 'Z'
    except FileNotFoundError:
        return False


def listed_nodes():
    """Return the node names the warm daemon has now (one socket query, no process)."""
    conn = daemon_link.DaemonConnection.connect(daemon_link.daemon_key())
    try:
        return {ns.rstrip('/') + '/' + n for n, ns in conn.call('get_node_names_and_namespaces')}
    finally:
        conn.close()


def wait_for(predicate, timeout_s, poll_s=0.05):
    """Return the seconds until `predicate()` held, or None after `timeout_s`."""
    start = time.monotonic()
    while time.monotonic() - start < timeout_s:
        if predicate():
            return time.monotonic() - start
        time.sleep(poll_s)
    return None


def test_daemon_start_status_stop_and_idle_exit():
    assert ros2('daemon', 'status').stdout == 'The daemon is not running\n'
    assert ros2('daemon', 'stop').stdout == 'The daemon is not running\n'
    started = ros2('daemon', 'start')
    assert (started.returncode, started.stdout) == (0, 'The daemon has been started\n'), \
        started.stderr
    assert ros2('daemon', 'start').stdout == 'The daemon is already running\n'
    assert ros2('daemon', 'status').stdout == 'The daemon is running\n'
    (record,) = our_daemons()
    assert pid_alive(record['pid'])
    # Keyed by the discovery settings too: another range is another daemon (none runs there).
    other = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET')
    assert ros2('daemon', 'status', env=other).stdout == 'The daemon is not running\n'
    stopped = ros2('daemon', 'stop')
    assert stopped.stdout == 'The daemon has been stopped\n'
    assert wait_for(lambda: not pid_alive(record['pid']), 10.0) is not None
    assert ros2('daemon', 'status').stdout == 'The daemon is not running\n'
    assert not our_daemons()

    idle = dict(os.environ, ROS2CLI_LITE_DAEMON_IDLE_S='1')
    assert ros2('daemon', 'start', env=idle).stdout == 'The daemon has been started\n'
    (record,) = our_daemons()
    # Its main thread turns zombie some 20 ms before the last thread lets go of the lock.
    assert wait_for(lambda: not pid_alive(record['pid']) and not our_daemons(), 15.0) \
        is not None, 'an idle daemon must exit by itself'


def test_listing_verbs_through_the_daemon_equal_a_fresh_node(start_process):
    start_process(sys.executable, FOREIGN)
    # Four first calls at once: one daemon starts, all four wait until it has seen the graph.
    firsts = [subprocess.Popen(
        [sys.executable, '-m', 'ros2cli_lite', 'node', 'list'], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True) for _ in range(4)]
    for proc in firsts:
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        assert '/foreign_node' in out.splitlines(), out + err
    assert len(our_daemons()) == 1
    for verb in (['node', 'list'], ['node', 'info', '/foreign_node'], ['topic', 'list', '-t'],
                 ['service', 'list', '-t'], ['node', 'list', '-a'], ['node', 'list', '-c']):
        warm = ros2(*verb)
        fresh = ros2(*verb, '--no-daemon')
        assert warm.returncode == fresh.returncode == 0, warm.stderr + fresh.stderr
        if verb == ['node', 'list', '-a']:
            # Each shows its own hidden node: the daemon's, or the fresh `_ros2cli_<pid>`.
            assert any(n.startswith('/_ros2cli_daemon_') for n in warm.stdout.split())
            assert [n for n in warm.stdout.split() if not n.startswith('/_ros2cli')] == \
                [n for n in fresh.stdout.split() if not n.startswith('/_ros2cli')]
        else:
            assert warm.stdout == fresh.stdout, verb
    missing = ros2('node', 'info', '/no_such_node', '--spin-time', '1')
    assert (missing.returncode, missing.stderr.strip()) == (1, "Unable to find node '/no_such_node'")
    assert len(our_daemons()) == 1


@pytest.mark.serial
def test_warm_daemon_answers_at_once_and_follows_the_graph(start_process):
    """
    GIVEN a warm daemon WHEN a node starts, then exits cleanly, then another is killed THEN
    `ros2 node list` answers well within the spin time and shows each change: a new node within
    10 s of its process start, a clean exit within 3 s, a SIGKILL within Fast DDS's lease (20 s)
    plus one announcement period.
    """
    first_s, first = timed_ros2('node', 'list')
    assert first.returncode == 0, first.stderr
    assert first_s >= DEFAULT_SPIN_TIME_S, 'the first call waits for the new daemon to discover'
    warm_s, warm = timed_ros2('node', 'list')
    assert warm.returncode == 0 and '/late_node' not in warm.stdout
    assert warm_s < DEFAULT_SPIN_TIME_S / 2, f'warm call took {warm_s:.2f} s'

    late = start_process(sys.executable, FOREIGN, '--ros-args', '-r', '__node:=late_node')
    appeared = wait_for(lambda: '/late_node' in listed_nodes(), 10.0)
    assert appeared is not None, 'a node started after the daemon must appear'
    assert '/late_node' in ros2('node', 'list').stdout.splitlines()
    late.proc.send_signal(signal.SIGINT)
    late.proc.wait(timeout=10)
    left = wait_for(lambda: '/late_node' not in listed_nodes(), 3.0)
    assert left is not None, 'a node that exits must disappear'
    assert '/late_node' not in ros2('node', 'list').stdout.splitlines()

    killed = start_process(sys.executable, FOREIGN, '--ros-args', '-r', '__node:=killed_node')
    assert wait_for(lambda: '/killed_node' in listed_nodes(), 10.0) is not None
    os.killpg(killed.proc.pid, signal.SIGKILL)
    killed.proc.wait(timeout=10)
    gone = wait_for(lambda: '/killed_node' not in listed_nodes(), 26.0, poll_s=0.2)
    print(f'first call {first_s:.2f} s, warm call {warm_s:.2f} s, new node seen after '
          f'{appeared:.2f} s, clean exit gone after {left:.2f} s, SIGKILL gone after {gone} s')
    assert gone is not None, 'a killed node must disappear once its lease runs out'
