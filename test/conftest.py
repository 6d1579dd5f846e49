"""Shared fixtures of the integration tests: an isolated ROS domain and real node processes.

Every test here talks to real nodes in separate processes, only through topics, services and
parameters, and always shuts them down (the process group is killed at teardown).
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'


LOCKED_DOMAIN = None
"""The ROS domain this pytest process holds the lock of (a string, as ROS_DOMAIN_ID)."""


def _pick_domain():
    """Return a ROS domain no other test session on this machine holds (a lock file each)."""
    from quad_attitude_control.ros_domain import private_domain
    return private_domain(20, 80)


# A ROS_DOMAIN_ID given by the caller is kept, except in a pytest-xdist worker: the workers
# inherit the controller's environment (with the domain this file picked there), and workers
# sharing one domain would see each other's nodes. Each worker holds a domain of its own.
if 'PYTEST_XDIST_WORKER' in os.environ or 'ROS_DOMAIN_ID' not in os.environ:
    LOCKED_DOMAIN = _pick_domain()
    os.environ['ROS_DOMAIN_ID'] = LOCKED_DOMAIN
# UDP on 127.0.0.1 only, no shared memory (scripts/env.sh; test_transport.py checks it).
from quad_attitude_control.ros_domain import loopback_transport  # noqa: E402 (after the path)
loopback_transport(force=True)
os.environ.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '0')
# A `ros2` graph daemon a test starts (ros2cli_lite.daemon_link) runs detached, outside the
# test's process groups: `stop_graph_daemons` ends it after each test; should a test be killed
# first, it still exits after this idle time [s] instead of the user's default of 2 h.
os.environ['ROS2CLI_LITE_DAEMON_IDLE_S'] = '120'


def pytest_configure(config):
    config.addinivalue_line(
        'markers', 'serial: timing-sensitive (stop deadlines, latency bounds, real-time rates) or '
        'loads the cores itself; `make test` runs these one at a time after the parallel pass')


def executable(package, name):
    """Return the path of a colcon-installed executable, as `ros2 run` resolves it."""
    path = INSTALL / package / 'lib' / package / name
    if not path.exists():
        raise FileNotFoundError(f'{path} is missing: run `make build` first.')
    return path


class NodeProcess:
    """A node started as its own process group; `stop()` ends it and everything it started."""

    def __init__(self, argv, env=None, log_path=None):
        self.argv = [str(a) for a in argv]
        self.log_path = log_path
        self._log = open(log_path, 'w') if log_path else subprocess.DEVNULL
        self.proc = subprocess.Popen(
            self.argv, env=env or os.environ.copy(), stdout=self._log,
            stderr=subprocess.STDOUT, start_new_session=True)

    def alive(self):
        return self.proc.poll() is None

    def log(self):
        return Path(self.log_path).read_text() if self.log_path else ''

    def stop(self, timeout=5.0):
        if self.alive():
            try:
                os.killpg(self.proc.pid, signal.SIGINT)
                self.proc.wait(timeout=timeout)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                pass
        if self.alive():
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait(timeout=timeout)
        if self._log is not subprocess.DEVNULL:
            self._log.close()


@pytest.fixture(autouse=True)
def stop_graph_daemons():
    """After each test, stop every `ros2` daemon of this process's ROS domain (none leaks)."""
    yield
    from ros2cli_lite import daemon_link
    domain = os.environ['ROS_DOMAIN_ID']
    for record in daemon_link.running_daemons():
        key = record['key']
        if json.loads(key)['ROS_DOMAIN_ID'] == domain:
            daemon_link.stop(key)


@pytest.fixture
def start_node(tmp_path):
    """Start `package/executable` (args, --ros-args ...) as a real process; stopped at teardown."""
    started = []

    def _start(package, exe, *args, env=None):
        log = tmp_path / f'{package}.{exe}.{len(started)}.log'
        node = NodeProcess([executable(package, exe), *args], env=env, log_path=log)
        started.append(node)
        return node

    yield _start
    for node in reversed(started):
        node.stop()


@pytest.fixture
def start_process(tmp_path):
    """Start any command (e.g. a plain rclpy script); stopped at teardown."""
    started = []

    def _start(*argv, env=None):
        log = tmp_path / f'proc.{len(started)}.log'
        proc = NodeProcess(list(argv), env=env, log_path=log)
        started.append(proc)
        return proc

    yield _start
    for proc in reversed(started):
        proc.stop()


@pytest.fixture
def rclpy_node():
    """An rclpy node inside the test process, for probing the graph; shut down at teardown."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f'test_probe_{os.getpid()}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.executor_for_test = executor
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


def spin_until(node, predicate, timeout=5.0):
    """Spin the probe node until `predicate()` holds or `timeout` [s] passes; return it."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        node.executor_for_test.spin_once(timeout_sec=0.01)
    return predicate()


PYTHON = sys.executable
