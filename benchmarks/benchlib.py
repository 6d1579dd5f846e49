"""Small helpers shared by the bench scripts: timing and the JSON figure contract."""
import argparse
import json
import statistics
import time
from pathlib import Path


def parse_args(description):
    """Parse the common bench arguments: --out FILE and --quick."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument('--out', type=Path, help='write the figures as JSON here')
    parser.add_argument('--quick', action='store_true', help='fewer repetitions')
    return parser.parse_args()


class StealMeter:
    """
    CPU time the hypervisor took from this VM's vCPUs (the `steal` column of /proc/stat).

    `with StealMeter() as m: ...` then `m.pct` is the share [%] of all CPU time over the block
    that was stolen (None where /proc/stat is missing). A lockstep graph is a ping-pong of
    wake-ups, so a few % of steal costs it far more than a few % of speed (measured here:
    0 % -> 90x real time, 11 % -> 45x).
    """

    @staticmethod
    def _read():
        try:
            with open('/proc/stat') as f:
                fields = [int(x) for x in f.readline().split()[1:]]
        except (OSError, ValueError):
            return None
        return fields if len(fields) >= 8 else None

    def __enter__(self):
        """Read the counters at the start."""
        self._start = self._read()
        self.pct = None
        return self

    def __exit__(self, *exc):
        """Read them at the end and set pct."""
        end = self._read()
        if self._start is not None and end is not None:
            d = [b - a for a, b in zip(self._start, end)]
            self.pct = 100.0 * d[7] / max(sum(d), 1)
        return False

    def rounded(self):
        """Return pct rounded for bench.json (None if unknown)."""
        return None if self.pct is None else round(self.pct, 2)

    def label(self):
        """Return 'steal x.x %' for a printout ('' if unknown)."""
        return '' if self.pct is None else f'steal {self.pct:.1f} %'


def median_time_s(fn, repeats, warmup=1):
    """Return the median wall time [s] of `fn()` over `repeats` calls after `warmup` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def figure(value, unit, target, runs):
    """Return one figure in the bench.json format ("machine" is added by run_all.py)."""
    return {'value': None if value is None else float(value), 'unit': unit,
            'target': target, 'runs': int(runs)}


def emit(figures, out):
    """Print the figures and write them to `out` (if given)."""
    for name, fig in figures.items():
        value = 'n/a' if fig['value'] is None else f"{fig['value']:.4g}"
        print(f"{name:<40}{value:>14} {fig['unit']:<12} target {fig['target']}")
    if out:
        Path(out).write_text(json.dumps(figures, indent=2) + '\n')


def stop_process_groups(procs):
    """SIGINT every process group of `procs`, SIGKILL what is left after 5 s."""
    import os
    import signal
    import subprocess
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
