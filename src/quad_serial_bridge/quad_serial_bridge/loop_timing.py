"""
Where the bridge's time goes: rolling windows of delays [ms] and the garbage collector's pauses.

The bridge reports them on /diagnostics (tick_late_ms_*, write_ms_max, gc_pause_ms_max), so a
late command frame can be traced to its cause: the tick thread woken late (the CPU or the GIL
taken by others), a slow port write, or a collection (pure, no rclpy).
"""
import gc
import time


class Window:
    """The last `size` values [ms] of one delay, with its p99 and maximum as strings."""

    def __init__(self, size=500):
        """Start empty."""
        self.size = size
        self.values = []

    def add(self, value_ms):
        """Record one value [ms]."""
        self.values.append(value_ms)
        if len(self.values) > 2 * self.size:
            del self.values[:-self.size]

    def p99(self):
        """Return the 99th percentile of the window as '%.2f' ('nan' if empty)."""
        v = sorted(self.values[-self.size:])
        return '%.2f' % v[min(len(v) - 1, int(0.99 * len(v)))] if v else 'nan'

    def max(self):
        """Return the maximum of the window as '%.2f' ('nan' if empty)."""
        v = self.values[-self.size:]
        return '%.2f' % max(v) if v else 'nan'


class GcPauses:
    """Time every garbage collection of this process (gc.callbacks) into a Window."""

    def __init__(self):
        """Register the timing callback in gc.callbacks."""
        self.window = Window()
        self.collections = 0
        self.by_generation = [Window(100) for _ in range(3)]
        self._start = None
        gc.callbacks.append(self._on_gc)

    def _on_gc(self, phase, info):
        if phase == 'start':
            self._start = time.perf_counter()
        elif self._start is not None:
            ms = (time.perf_counter() - self._start) * 1e3
            self.window.add(ms)
            self.by_generation[info['generation']].add(ms)
            self.collections += 1
            self._start = None

    def close(self):
        """Unhook."""
        if self._on_gc in gc.callbacks:
            gc.callbacks.remove(self._on_gc)
