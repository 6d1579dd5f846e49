"""
The hidden node every verb uses, with the discovery waits that replace the ros2 daemon.

ros2cli asks its daemon, which already knows the graph; without a daemon a fresh node has to
discover it. Verbs that need one thing (a node, a topic, a service) wait until it appears.
Verbs that list the graph spin for --spin-time: with Fast DDS here a new participant sees an
existing one after 0.02 s in most runs but after up to ~3 s (one announcement period) in the
others, so an early stop on a quiet graph would miss nodes.
"""
from collections import namedtuple
import os
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden

NodeName = namedtuple('NodeName', ('name', 'namespace', 'full_name'))

DEFAULT_SPIN_TIME_S = 3.5
DEFAULT_WAIT_S = 8.0
QUIET_S = 0.3
POLL_S = 0.05


def add_spin_time_argument(parser):
    """Add ros2cli's discovery options: --spin-time, and --no-daemon (which changes nothing)."""
    parser.add_argument(
        '--spin-time', type=float, default=DEFAULT_SPIN_TIME_S,
        help='Spin time in seconds to wait for discovery (default: %(default)s)')
    parser.add_argument(
        '--no-daemon', action='store_true', help='Do not spawn nor use an already running daemon')


def absolute_node_name(name):
    """Return `name` with a leading slash, as ros2cli reads node names."""
    if name is None:
        return None
    return name if name.startswith('/') else '/' + name


def full_name(name, namespace):
    """Join a node name and its namespace into '/ns/name'."""
    return namespace.rstrip('/') + '/' + name


class CliNode:
    """Context manager: rclpy initialised, one hidden node (`_ros2cli_<pid>`), shut down after."""

    def __init__(self, node_name=None):
        self._name = node_name or f'_ros2cli_{os.getpid()}'
        self.node = None
        self.context = None
        self.executor = None

    def __enter__(self):
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        self.node = rclpy.create_node(
            self._name, context=self.context, start_parameter_services=False,
            enable_rosout=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        return self

    def __exit__(self, *exc):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        return False

    def ok(self):
        """Return True while the context has not been shut down (e.g. by Ctrl-C)."""
        return self.context.ok()

    def spin_once(self, timeout_s=POLL_S):
        """Process ready callbacks, waiting at most `timeout_s` [s]."""
        self.executor.spin_once(timeout_sec=timeout_s)

    def spin_until_future(self, future, timeout_s=None):
        """Spin until `future` is done or `timeout_s` [s] passes (None: no limit)."""
        self.executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        return future.done()

    def wait_until(self, predicate, timeout_s=DEFAULT_WAIT_S):
        """Spin until `predicate()` is true or `timeout_s` [s] passes; return its last value."""
        deadline = time.monotonic() + timeout_s
        while self.ok():
            if predicate():
                return True
            if time.monotonic() >= deadline:
                return bool(predicate())
            self.spin_once()
        return False

    def spin_for(self, duration_s):
        """Spin for `duration_s` [s] (discovery goes on meanwhile)."""
        deadline = time.monotonic() + duration_s
        while self.ok() and time.monotonic() < deadline:
            self.spin_once()

    def settle(self, spin_time_s, signature=None):
        """
        Spin until the graph seen has stopped changing for QUIET_S, at most `spin_time_s` [s].

        Until anything besides this node shows up, wait the whole `spin_time_s`.
        """
        signature = signature or self.graph_signature
        deadline = time.monotonic() + spin_time_s
        last, last_change = signature(), time.monotonic()
        while self.ok() and time.monotonic() < deadline:
            self.spin_once()
            now_sig, now = signature(), time.monotonic()
            if now_sig != last:
                last, last_change = now_sig, now
            elif self._sees_others() and now - last_change >= QUIET_S:
                return

    def _sees_others(self):
        return any(name != self._name for name, _ in self.node.get_node_names_and_namespaces())

    def graph_signature(self):
        """Return a hashable snapshot of the nodes, topics and services in the graph."""
        return (
            tuple(sorted(self.node.get_node_names_and_namespaces())),
            tuple(sorted((n, tuple(t)) for n, t in self.node.get_topic_names_and_types())),
            tuple(sorted((n, tuple(t)) for n, t in self.node.get_service_names_and_types())))

    def node_names(self, include_hidden=False):
        """Return the NodeName of every node in the graph (hidden ones only if asked)."""
        names = [
            NodeName(n, ns, full_name(n, ns))
            for n, ns in self.node.get_node_names_and_namespaces()]
        return [n for n in names if include_hidden or not n.name.startswith('_')]

    def find_node(self, name, include_hidden=False):
        """Return the NodeName whose full name is `name`, or None."""
        for node_name in self.node_names(include_hidden=True):
            if node_name.full_name == name:
                if include_hidden or not node_name.name.startswith('_'):
                    return node_name
        return None

    def topic_names_and_types(self, include_hidden=False):
        """Return sorted (topic name, [types]) pairs, hidden topics only if asked."""
        return sorted(
            (n, t) for n, t in self.node.get_topic_names_and_types()
            if include_hidden or not topic_or_service_is_hidden(n))

    def service_names_and_types(self, include_hidden=False):
        """Return sorted (service name, [types]) pairs, hidden services only if asked."""
        return sorted(
            (n, t) for n, t in self.node.get_service_names_and_types()
            if include_hidden or not topic_or_service_is_hidden(n))

    def expand_topic(self, topic_name):
        """Return `topic_name` expanded to a full name relative to this node."""
        from rclpy.expand_topic_name import expand_topic_name
        return expand_topic_name(topic_name, self.node.get_name(), self.node.get_namespace())
