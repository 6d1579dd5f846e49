"""
Where the verbs read the graph: the daemon (`open_graph`), or a hidden node of their own.

A fresh node has to discover the graph: verbs that need one thing (a node, a topic, a service)
wait until it appears; verbs that list the graph spin for --spin-time, because with Fast DDS
here a new participant sees an existing one after 0.02 s in most runs but after up to ~3 s (one
announcement period) in the others, so an early stop on a quiet graph would miss nodes. The
daemon (daemon_server) is a node that stays on the graph, so a listing verb asks it and
answers at once; only a daemon younger than --spin-time makes the caller wait for the rest.
Both sources offer the same queries (GraphQueries over rclpy Node's graph methods). No rclpy
import on the daemon path: it would cost a warm `ros2 node list` 0.3 s.
"""
from collections import namedtuple
import os
import time

from ros2cli_lite import daemon_link

NodeName = namedtuple('NodeName', ('name', 'namespace', 'full_name'))

DEFAULT_SPIN_TIME_S = 3.5
DEFAULT_WAIT_S = 8.0
QUIET_S = 0.3
POLL_S = 0.05


def add_spin_time_argument(parser):
    """Add ros2cli's discovery options: --spin-time, and --no-daemon (a node of its own)."""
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


def topic_or_service_is_hidden(name):
    """Return True if any token of `name` starts with '_' (ROS 2's hidden-name rule)."""
    return any(token.startswith('_') for token in name.split('/'))


def open_graph(args, node_name=None):
    """
    Return the graph source of a verb (a context manager).

    That is the daemon (started if none runs), or with --no-daemon (or when no daemon can be
    started) a hidden node of its own (CliNode).
    """
    if not getattr(args, 'no_daemon', False):
        try:
            return DaemonGraph(daemon_link.connect_or_spawn())
        except daemon_link.DaemonUnavailable:
            pass
    return CliNode(node_name)


class GraphQueries:
    """The graph questions of the verbs, over `self.graph` (an rclpy Node, or the daemon)."""

    graph = None
    own_name = None

    def node_names(self, include_hidden=False):
        """Return the NodeName of every node in the graph (hidden ones only if asked)."""
        names = [
            NodeName(n, ns, full_name(n, ns))
            for n, ns in self.graph.get_node_names_and_namespaces()]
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
            (n, t) for n, t in self.graph.get_topic_names_and_types()
            if include_hidden or not topic_or_service_is_hidden(n))

    def service_names_and_types(self, include_hidden=False):
        """Return sorted (service name, [types]) pairs, hidden services only if asked."""
        return sorted(
            (n, t) for n, t in self.graph.get_service_names_and_types()
            if include_hidden or not topic_or_service_is_hidden(n))

    def graph_signature(self):
        """Return a hashable snapshot of the nodes, topics and services in the graph."""
        return (
            tuple(sorted(tuple(n) for n in self.graph.get_node_names_and_namespaces())),
            tuple(sorted((n, tuple(t)) for n, t in self.graph.get_topic_names_and_types())),
            tuple(sorted((n, tuple(t)) for n, t in self.graph.get_service_names_and_types())))

    def node_endpoints(self, name, namespace):
        """Return [(section title, [(name, [types])])] of one node, as `ros2 node info` prints."""
        g = self.graph
        return [
            ('Subscribers', g.get_subscriber_names_and_types_by_node(name, namespace)),
            ('Publishers', g.get_publisher_names_and_types_by_node(name, namespace)),
            ('Service Servers', g.get_service_names_and_types_by_node(name, namespace)),
            ('Service Clients', g.get_client_names_and_types_by_node(name, namespace)),
            ('Action Servers', g.get_action_server_names_and_types_by_node(name, namespace)),
            ('Action Clients', g.get_action_client_names_and_types_by_node(name, namespace)),
        ]

    def _sees_others(self):
        return any(
            name != self.own_name for name, _ in self.graph.get_node_names_and_namespaces())

    def ok(self):
        """Return True while the verb may go on (False after Ctrl-C shut a node down)."""
        return True

    def spin_once(self, timeout_s=None):
        """Let discovery go on for a moment [s]."""
        time.sleep(POLL_S if timeout_s is None else timeout_s)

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


class _DaemonProxy:
    """rclpy Node's graph methods, each answered by the daemon (lists where rclpy has tuples)."""

    def __init__(self, connection):
        self._connection = connection
        self.min_age_s = 0.0

    def __getattr__(self, name):
        def query(*args):
            return self._connection.call(name, *args, min_age_s=self.min_age_s)
        return query


class DaemonGraph(GraphQueries):
    """Context manager over a daemon connection: the graph as the daemon has seen it."""

    def __init__(self, connection):
        self.connection = connection
        self.graph = _DaemonProxy(connection)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.connection.close()
        return False

    def discover(self, spin_time_s):
        """Return once the daemon has been on the graph for `spin_time_s` [s] (warm: at once)."""
        self.connection.call('ping', min_age_s=spin_time_s)

    def is_warm(self, spin_time_s):
        """Return True if the daemon has been on the graph for `spin_time_s` [s]."""
        self.connection.call('ping')
        return self.connection.age_s >= spin_time_s


class CliNode(GraphQueries):
    """Context manager: rclpy initialised, one hidden node (`_ros2cli_<pid>`), shut down after."""

    def __init__(self, node_name=None):
        self._name = node_name or f'_ros2cli_{os.getpid()}'
        self.own_name = self._name
        self.node = None
        self.context = None
        self.executor = None

    @property
    def graph(self):
        """Return the node itself plus rclpy's action queries as methods (as the daemon has)."""
        return _NodeGraph(self.node)

    def __enter__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        self.node = rclpy.create_node(
            self._name, context=self.context, start_parameter_services=False,
            enable_rosout=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        return self

    def __exit__(self, *exc):
        import rclpy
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

    def spin_for(self, duration_s):
        """Spin for `duration_s` [s] (discovery goes on meanwhile)."""
        deadline = time.monotonic() + duration_s
        while self.ok() and time.monotonic() < deadline:
            self.spin_once()

    def discover(self, spin_time_s):
        """Spin for `spin_time_s` [s]: a fresh node's view of the graph after that."""
        self.spin_for(spin_time_s)

    def is_warm(self, spin_time_s):
        """Return False: a node of its own has only just joined the graph."""
        return False

    def expand_topic(self, topic_name):
        """Return `topic_name` expanded to a full name relative to this node."""
        from rclpy.expand_topic_name import expand_topic_name
        return expand_topic_name(topic_name, self.node.get_name(), self.node.get_namespace())


class _NodeGraph:
    """An rclpy Node seen as a graph source: its own methods, and rclpy's action queries."""

    def __init__(self, node):
        self._node = node

    def __getattr__(self, name):
        if name.startswith('get_action_'):
            from rclpy.action import graph
            query = getattr(graph, name)
            return lambda *args: query(self._node, *args)
        return getattr(self._node, name)
