"""
The client side of the graph daemon: where it listens, how to reach, start and stop it.

One daemon per discovery setting: the socket's name is a hash of ROS_DOMAIN_ID, the RMW, every
discovery and security variable and the Python interpreter (`daemon_key`), so a command on
domain 23 never asks the daemon of domain 24, and two virtual environments never share one.
The daemon holds an exclusive lock on `<hash>.lock` for its whole life (it writes its pid and
key there): whoever holds it is the one daemon of that key, and a crashed daemon's lock is free
again. The wire is one JSON object per line over a Unix socket (`<hash>.sock`), no rclpy here:
a warm `ros2 node list` pays neither rclpy's import nor a DDS participant.
"""
import fcntl
import hashlib
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

KEY_VARIABLES = (
    'ROS_DOMAIN_ID', 'RMW_IMPLEMENTATION', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS',
    'ROS_LOCALHOST_ONLY', 'FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE',
    'RMW_FASTRTPS_USE_QOS_FROM_XML', 'FASTDDS_BUILTIN_TRANSPORTS', 'CYCLONEDDS_URI',
    'ROS_SECURITY_ENABLE', 'ROS_SECURITY_STRATEGY', 'ROS_SECURITY_KEYSTORE',
    'ROS_SECURITY_ENCLAVE_OVERRIDE')
"""The environment that decides which DDS graph a participant joins (and how)."""

IDLE_ENV = 'ROS2CLI_LITE_DAEMON_IDLE_S'
DEFAULT_IDLE_S = 7200.0
"""The daemon exits after this long [s] without a request (IDLE_ENV overrides it)."""

SPAWN_TIMEOUT_S = 20.0
REPLY_TIMEOUT_S = 30.0


class DaemonUnavailable(Exception):
    """The daemon could not be reached (or started) in time."""


def daemon_key(environ=None):
    """Return the daemon's identity: the discovery environment and the interpreter, as text."""
    environ = os.environ if environ is None else environ
    pairs = {name: environ.get(name, '') for name in KEY_VARIABLES}
    pairs['ROS_DOMAIN_ID'] = pairs['ROS_DOMAIN_ID'] or '0'
    pairs['python'] = sys.executable
    return json.dumps(pairs, sort_keys=True)


def runtime_dir():
    """Return the per-user folder of the sockets and locks (created 0700)."""
    base = os.environ.get('XDG_RUNTIME_DIR') or tempfile.gettempdir()
    path = os.path.join(base, f'ros2cli_lite-{os.getuid()}')
    os.makedirs(path, mode=0o700, exist_ok=True)
    return path


def paths(key):
    """Return (socket path, lock path) of the daemon of `key`."""
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    base = os.path.join(runtime_dir(), digest)
    return base + '.sock', base + '.lock'


def lock_holder(lock_path):
    """Return the daemon record {pid, key} if a live daemon holds `lock_path`, else None."""
    try:
        fd = os.open(lock_path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            with open(lock_path) as f:
                text = f.read()
            try:
                return json.loads(text)
            except ValueError:
                return {'pid': None, 'key': None}
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


class DaemonConnection:
    """One connection to a running daemon; `call(name, *args)` returns the daemon's answer."""

    def __init__(self, sock, key):
        self._sock = sock
        self._file = sock.makefile('rwb')
        self.key = key
        self.age_s = 0.0

    @classmethod
    def connect(cls, key):
        """Connect to the daemon of `key`; raise OSError if none listens."""
        sock_path, _ = paths(key)
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        sock.settimeout(REPLY_TIMEOUT_S)
        try:
            sock.connect(sock_path)
        except OSError:
            sock.close()
            raise
        return cls(sock, key)

    def call(self, name, *args, min_age_s=0.0):
        """
        Ask the daemon `name(*args)` (a graph query of rclpy's Node) and return its value.

        The daemon answers once it has been on the graph for `min_age_s` [s]: a daemon just
        started knows as little as a fresh node.
        """
        request = {'call': name, 'args': list(args), 'min_age_s': min_age_s}
        try:
            self._file.write(json.dumps(request).encode() + b'\n')
            self._file.flush()
            line = self._file.readline()
        except OSError as e:
            raise DaemonUnavailable(f'the daemon stopped answering: {e}') from None
        if not line:
            raise DaemonUnavailable('the daemon closed the connection')
        reply = json.loads(line)
        if reply.get('key') != self.key:
            raise DaemonUnavailable('the daemon on this socket serves another graph')
        if 'error' in reply:
            raise DaemonUnavailable(reply['error'])
        self.age_s = reply['age_s']
        return reply['value']

    def close(self):
        """Close the connection (the daemon keeps running)."""
        try:
            self._file.close()
        finally:
            self._sock.close()


def spawn(key):
    """Start a daemon for the current environment (it exits at once if one already runs)."""
    idle_s = os.environ.get(IDLE_ENV, str(DEFAULT_IDLE_S))
    subprocess.Popen(
        [sys.executable, '-m', 'ros2cli_lite.daemon_server', '--idle-timeout', idle_s],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True, close_fds=True, env=os.environ.copy())


def connect_or_spawn(key=None, timeout_s=SPAWN_TIMEOUT_S):
    """Return a DaemonConnection, starting the daemon first if none runs; raise if in vain."""
    key = key or daemon_key()
    try:
        return DaemonConnection.connect(key)
    except OSError:
        pass
    spawn(key)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        time.sleep(0.05)
        try:
            return DaemonConnection.connect(key)
        except OSError:
            continue
    raise DaemonUnavailable(f'no daemon answered within {timeout_s:.0f} s')


def is_running(key=None):
    """Return True if the daemon of `key` (default: this environment) answers."""
    try:
        conn = DaemonConnection.connect(key or daemon_key())
    except OSError:
        return False
    try:
        conn.call('ping')
        return True
    except (DaemonUnavailable, ValueError):
        return False
    finally:
        conn.close()


def stop(key=None, timeout_s=10.0):
    """
    Stop the daemon of `key` (default: this environment); return False if none was running.

    Asks it to shut down; a daemon that does not let go of its lock in `timeout_s` [s] is
    killed (its pid is in the lock file).
    """
    key = key or daemon_key()
    sock_path, lock_path = paths(key)
    holder = lock_holder(lock_path)
    if holder is None:
        return False
    try:
        conn = DaemonConnection.connect(key)
        try:
            conn.call('shutdown')
        finally:
            conn.close()
    except (OSError, DaemonUnavailable, ValueError):
        pass
    deadline = time.monotonic() + timeout_s
    while lock_holder(lock_path) is not None:
        if time.monotonic() >= deadline:
            if holder.get('pid'):
                try:
                    os.kill(holder['pid'], signal.SIGKILL)
                except ProcessLookupError:
                    pass
            time.sleep(0.2)
            break
        time.sleep(0.05)
    return True


def running_daemons():
    """Return the record {pid, key} of every live daemon of this user."""
    folder = runtime_dir()
    found = []
    for name in sorted(os.listdir(folder)):
        if name.endswith('.lock'):
            holder = lock_holder(os.path.join(folder, name))
            if holder and holder.get('key'):
                found.append(holder)
    return found
