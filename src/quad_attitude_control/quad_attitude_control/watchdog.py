"""
The attitude watchdog: a thread that calls back when no sample was fed for a timeout.

The controller's stop command must reach the stand within `watchdog_s` (0.1 s) of the last
/attitude sample, like the bridge's stop after a telemetry loss. Checked from an executor timer
(every 10 ms, from the last sample's arrival) it went out 104-132 ms after the last sample: the
timer's period, the sample's transport delay and the executor's wake-up all came on top of the
100 ms. Here a thread of its own sleeps until the exact deadline and fires `STOP_LEAD_S` early
(as serial_bridge's supervisor, quad_serial_bridge.link), then again every timeout while no
sample comes. Pure Python: no rclpy import.

The count starts when the sample was taken, not when it arrived: `feed(delay_s)` moves the
start back by the sample's transport delay (`transport_delay`, from its header stamp). Counted
from the arrival, a last sample delayed 12-23 ms on the way (plant_sim and the controller beside
two busy processes, load ~10) put the stop 98-109 ms after the sample's stamp: the lead covers
the thread's wake-up, not the transport as well.

`WriteStalls` times the node's DDS writes. Over Fast DDS shared memory a write blocks ~1 s
after a process was killed (SIGKILL) while it wrote to the same reader's port (the port's lock
left held; docs/controller.md), and rclpy's publish keeps the GIL meanwhile: no answer and no
stop can leave the node, the watchdog's thread does not even run (issue 23: plant-kill stops
of 723-1124 ms under the LOCALHOST range). The project's transport is UDP on 127.0.0.1 without
shared memory now (docs/ros_interface.md, "Transport"); the report stays for a graph run with
other DDS settings, or another cause: the node cannot push a stop through, but it says so.
"""
import threading
import time

# The stop goes out this long before the timeout has passed since the last sample was taken
# [s]: the thread's wake-up under load and a delay beyond MAX_DELAY_S fit in it.
STOP_LEAD_S = 0.015
# A sample's transport delay is counted up to this [s] (a later one is taken as this late).
MAX_DELAY_S = 0.03
# A stamp older than this on arrival [s] (or in the future) is on another clock (a test's
# stamps, a bag played again, a host not synchronised): its sample counts from its arrival.
SAME_CLOCK_AGE_S = 0.1
# A DDS write that took longer than this [s] is reported (a blocked transport, not a slow step).
WRITE_STALL_S = 0.05


def transport_delay(age_s):
    """
    Return how long [s] a sample took to arrive, from `age_s`: arrival minus its header stamp.

    Both on the system clock (plant_sim in real time and serial_bridge stamp with it): the age,
    at most MAX_DELAY_S; 0 for a stamp that is not on this clock (age outside
    [0, SAME_CLOCK_AGE_S]), so such a sample counts from its arrival as before.
    """
    if not 0.0 <= age_s <= SAME_CLOCK_AGE_S:
        return 0.0
    return min(age_s, MAX_DELAY_S)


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

    def feed(self, delay_s=0.0):
        """Restart the count: a sample arrived now, taken delay_s [s] ago."""
        with self._cond:
            before = None if self._last is None else self._due()
            self._last, self._fired = self._clock() - delay_s, None
            if before is None or self._due() < before:
                # The thread sleeps until a later deadline: after an expiry (the next one in a
                # whole timeout), or for a sample that left before the last one did.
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


class WriteStalls:
    """Make DDS writes and note each one that took longer than `bound_s` (a blocked transport)."""

    def __init__(self, bound_s=WRITE_STALL_S, clock=time.monotonic, wall=time.time):
        """Nothing noted yet; `wall` gives the system-clock start of a stall in reports."""
        self.bound_s = float(bound_s)
        self._clock, self._wall = clock, wall
        self.count = 0              # stalls so far
        self.max_s = 0.0            # the longest so far [s]
        self._new = []

    def write(self, publish, data, what):
        """Call `publish(data)`; note it (as `what`) if it took longer than bound_s."""
        start = self._clock()
        publish(data)
        took = self._clock() - start
        if took > self.bound_s:
            self.count += 1
            self.max_s = max(self.max_s, took)
            self._new.append((what, took, self._wall() - took))

    def pending(self):
        """Return True if a stall was noted since the last `take()`."""
        return bool(self._new)

    def take(self):
        """Return the stalls noted since the last call: [(what, seconds, system-clock start)]."""
        new, self._new = self._new, []
        return new
