"""
Start and stop the simulated graph's nodes as real processes (what `ros2 run` would start).

Every node runs in its own process group; `GraphProcesses.stop()` (also on SIGINT/SIGTERM and at
exit) ends them all, so an interrupted run leaves no stray processes.
"""
import atexit
import os
import signal
import subprocess
from pathlib import Path

from ament_index_python.packages import get_package_prefix


def executable(package, name):
    """Return <prefix>/lib/<package>/<name>, resolved as `ros2 run` does."""
    path = Path(get_package_prefix(package)) / 'lib' / package / name
    if not path.exists():
        raise FileNotFoundError(f'{path} does not exist: run `make build`.')
    return path


class GraphProcesses:
    """A set of node processes, stopped together."""

    def __init__(self, log_dir):
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.procs = []
        atexit.register(self.stop)
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous = signal.getsignal(sig)
            signal.signal(sig, self._on_signal(previous))

    def _on_signal(self, previous):
        def handler(signum, frame):
            self.stop()
            if callable(previous):
                previous(signum, frame)
            else:
                raise KeyboardInterrupt
        return handler

    def start(self, package, exe, ros_args=(), env=None):
        """Start one node; its output goes to <log_dir>/<exe>.log."""
        log = open(self.log_dir / f'{exe}.log', 'w')
        argv = [str(executable(package, exe)), '--ros-args', *ros_args]
        proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                env=env or os.environ.copy(), start_new_session=True)
        self.procs.append((proc, log))
        return proc

    def start_argv(self, name, argv, env=None):
        """Start any command line (e.g. a board process, `nice` in front); log <name>.log."""
        log = open(self.log_dir / f'{name}.log', 'w')
        proc = subprocess.Popen([str(a) for a in argv], stdout=log, stderr=subprocess.STDOUT,
                                env=env or os.environ.copy(), start_new_session=True)
        self.procs.append((proc, log))
        return proc

    def check_alive(self):
        """Raise RuntimeError naming the first node that has exited, with its log's tail."""
        for proc, log in self.procs:
            if proc.poll() is not None:
                log.flush()
                tail = Path(log.name).read_text().strip().splitlines()[-5:]
                raise RuntimeError(f'{Path(log.name).stem} exited with {proc.returncode}: '
                                   + ' | '.join(tail))

    def stop(self, timeout_s=5.0):
        """Stop every node: SIGINT, then SIGKILL after `timeout_s`."""
        for proc, _ in self.procs:
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        for proc, log in self.procs:
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                proc.wait()
            log.close()
        self.procs = []
