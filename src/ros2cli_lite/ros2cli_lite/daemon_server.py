"""
The graph daemon: one hidden node that stays on the graph and answers graph queries.

Started by the first listing command of an environment (`daemon_link.spawn`) or by
`ros2 daemon start`, detached (its own session, no terminal). It holds its key's lock for its
whole life, listens on its key's Unix socket, and answers the graph queries of rclpy's Node by
name (QUERIES), each at once unless the caller asks for a minimum age. It exits on
`ros2 daemon stop`, on SIGINT/SIGTERM, or after `--idle-timeout` seconds without a request.
"""
import argparse
import fcntl
import json
import os
import signal
import socketserver
import threading
import time

from ros2cli_lite import daemon_link

QUERIES = (
    'get_node_names_and_namespaces', 'get_topic_names_and_types', 'get_service_names_and_types',
    'get_publisher_names_and_types_by_node', 'get_subscriber_names_and_types_by_node',
    'get_service_names_and_types_by_node', 'get_client_names_and_types_by_node',
    'count_publishers', 'count_subscribers')
ACTION_QUERIES = (
    'get_action_server_names_and_types_by_node', 'get_action_client_names_and_types_by_node')


class GraphDaemon:
    """The daemon's node and its answers; `serve()` runs until stopped or idle."""

    def __init__(self, key, idle_timeout_s):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.key = key
        self.idle_timeout_s = idle_timeout_s
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        domain = json.loads(key)['ROS_DOMAIN_ID']
        self.node = rclpy.create_node(
            f'_ros2cli_daemon_{domain}_{os.getpid()}', context=self.context,
            start_parameter_services=False, enable_rosout=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.started = time.monotonic()
        self.last_request = self.started
        self.stopping = threading.Event()

    def age_s(self):
        """Return how long [s] the daemon's node has been on the graph."""
        return time.monotonic() - self.started

    def answer(self, request):
        """Return the reply object for one request (see daemon_link.DaemonConnection.call)."""
        self.last_request = time.monotonic()
        name, args = request.get('call'), request.get('args', [])
        wait_s = float(request.get('min_age_s', 0.0)) - self.age_s()
        if wait_s > 0:
            self.stopping.wait(wait_s)
        reply = {'key': self.key}
        if name == 'ping':
            value = os.getpid()
        elif name == 'shutdown':
            self.stopping.set()
            value = True
        elif name in QUERIES:
            value = getattr(self.node, name)(*args)
        elif name in ACTION_QUERIES:
            from rclpy.action import graph
            value = getattr(graph, name)(self.node, *args)
        else:
            reply['error'] = f'unknown query {name!r}'
            return reply
        reply['value'] = value
        reply['age_s'] = self.age_s()
        return reply

    def serve(self, sock_path):
        """Answer on `sock_path` until stopped, signalled or idle; then leave the graph."""
        daemon = self

        class Handler(socketserver.StreamRequestHandler):
            def handle(self):
                for line in self.rfile:
                    try:
                        reply = daemon.answer(json.loads(line))
                    except Exception as e:  # a bad request must not end the daemon
                        reply = {'key': daemon.key, 'error': f'{type(e).__name__}: {e}'}
                    self.wfile.write(json.dumps(reply).encode() + b'\n')
                    self.wfile.flush()

        class Server(socketserver.ThreadingUnixStreamServer):
            daemon_threads = True

        if os.path.exists(sock_path):
            os.unlink(sock_path)  # a dead daemon's socket: we hold the lock, so it is stale
        server = Server(sock_path, Handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        try:
            while not self.stopping.is_set() and self.context.ok():
                self.executor.spin_once(timeout_sec=0.2)
                if time.monotonic() - self.last_request > self.idle_timeout_s:
                    break
        finally:
            os.unlink(sock_path)
            server.shutdown()
            server.server_close()
            self.executor.shutdown()
            self.node.destroy_node()
            import rclpy
            rclpy.try_shutdown(context=self.context)


def take_lock(lock_path, key):
    """Return the open lock file if this process now holds the key's lock, else None."""
    fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    os.write(fd, json.dumps({'pid': os.getpid(), 'key': key}).encode())
    return fd


def main(argv=None):
    """Run the daemon of the current environment (exit 0 at once if it already runs)."""
    parser = argparse.ArgumentParser(prog='ros2cli_lite.daemon_server')
    parser.add_argument(
        '--idle-timeout', type=float, default=daemon_link.DEFAULT_IDLE_S,
        help='Exit after this many seconds without a request (default: %(default)s)')
    args = parser.parse_args(argv)
    key = daemon_link.daemon_key()
    sock_path, lock_path = daemon_link.paths(key)
    lock = take_lock(lock_path, key)
    if lock is None:
        return 0
    daemon = GraphDaemon(key, args.idle_timeout)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: daemon.stopping.set())
    daemon.serve(sock_path)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
