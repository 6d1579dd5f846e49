"""
The attitude watchdog: a thread that calls back when no sample was fed for a timeout.

The controller's stop command must reach the stand within `watchdog_s` (0.1 s) of the last
/attitude sample, like the bridge's stop after a telemetry loss. Checked from an executor timer
(every 10 ms, from the last sample's arrival) it went out 104-132 ms after the last sample: the
timer's period, the sample's transport delay and the executor's wake-up all came on top of the
100 ms. Here a thread of its own sleeps until the exact deadline and fires `STOP_LEAD_S` early
(as serial_bridge's supervisor, quad_serial_bridge.link), then again every timeout while no
sample comes. Pure Python: no rclpy import.
"""
import threading
import time

# The stop goes out this long before the timeout has passed since the last sample arrived [s]:
# the sample's transport delay and the thread's wake-up under load fit in it.
STOP_LEAD_S = 0.015


class Watchdog:
    """Call `on_expire()` (from its own thread) when `feed()` stops for timeout_s - lead_s."""

    def __init__(self, timeout_s, on_expire, lead_s=STOP_LEAD_S, clock=time.monotonic):
        """Arm nothing yet: the watchdog starts counting at the first `feed()`."""
        self._cond = threading.Condition()
        self._timeout_s = float(timeout_s)
        self._lead_s = float(lead_s)
        self._on_expire = on_expire
        self._clock = clock
        self._last = None           # time of the last feed
        self._fired = None          # time of the last expiry since that feed
        self._closed = False
        self.expiries = 0
        self._thread = threading.Thread(target=self._run, name='attitude_watchdog', daemon=True)

    def start(self):
        """Start the thread."""
        self._thread.start()

    def configure(self, timeout_s):
        """Set the timeout [s]; it applies from the next check."""
        with self._cond:
            self._timeout_s = float(timeout_s)
            self._cond.notify()

    def feed(self):
        """Restart the count: a sample arrived now."""
        with self._cond:
            first = self._last is None
            self._last, self._fired = self._clock(), None
            if first:
                self._cond.notify()

    def expired(self):
        """Return True if the watchdog fired since the last feed."""
        with self._cond:
            return self._fired is not None

    def close(self, timeout_s=1.0):
        """Stop the thread (no callback after this returns)."""
        with self._cond:
            self._closed = True
            self._cond.notify()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout_s)

    def _due(self):
        if self._fired is None:
            return self._last + max(self._timeout_s - self._lead_s, 0.0)
        return self._fired + self._timeout_s

    def _run(self):
        while True:
            with self._cond:
                while not self._closed:
                    if self._last is None:
                        self._cond.wait()
                        continue
                    wait = self._due() - self._clock()
                    if wait <= 0.0:
                        break
                    self._cond.wait(wait)
                if self._closed:
                    return
                self._fired = self._clock()
                self.expiries += 1
                since = self._fired - self._last
            self._on_expire(since)
