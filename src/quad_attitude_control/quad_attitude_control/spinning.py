"""
How the project's nodes spin: rclpy's EventsExecutor, driven by `spin_once` in a loop.

rclpy's EventsExecutor (C++) costs about a third of the CPU per lockstep step of the Python
SingleThreadedExecutor, which rebuilds its wait set on every `spin_once`. Its `spin()` stops
firing timers and ignores SIGINT in the Jazzy wheels here, so `spin_until_shutdown` calls
`spin_once` in a loop. QUAD_EXECUTOR=single (or the older QUAD_PLANT_EXECUTOR=single) selects
the SingleThreadedExecutor, for comparison.

Timing aids, all in `spin_until_shutdown`:
- The objects that exist once the node is built are frozen out of the garbage collector
  (`gc.freeze`), so a collection scans only what the loop allocates, not the ~10^5 objects of
  numba and rclpy (measured in the controller: a full collection takes 0.1-0.2 s, freezing
  6 us; the little garbage of start-up stays frozen).
- QUAD_RT_PRIORITY=N (1-99) puts every thread of the process on SCHED_FIFO priority N, so the
  loop is not queued behind batch jobs on a shared machine (needs CAP_SYS_NICE; without it a
  warning is logged and the node runs as before).
- `periodic`: a callback fired at absolute monotonic deadlines (start + k * period) from this
  loop itself: `spin_once` sleeps until `PERIODIC_SPIN_MARGIN_S` before the deadline, then the
  loop polls the monotonic clock until the deadline, so the callback runs within microseconds
  of it instead of a timer's wake-up delay (~0.1 ms, 0.4 ms at p99 here; the loop's thread
  also drops its timer slack from the default 50 us to 1 us). Messages that arrive
  in that tail (`spin_once(0)` costs ~70 us, so it is not polled) are handled right after the
  callback. A late deadline is never made up with a burst: the next one is the first in the
  future.
"""
import gc
import os
import time

import rclpy
from rclpy.executors import ExternalShutdownException

# The busy-poll tail before a periodic deadline [s] (larger than spin_once's p99 overshoot).
PERIODIC_SPIN_MARGIN_S = 0.0006


def make_executor():
    """Return the executor the nodes use (EventsExecutor unless QUAD_EXECUTOR=single)."""
    choice = os.environ.get('QUAD_EXECUTOR', os.environ.get('QUAD_PLANT_EXECUTOR', 'events'))
    if choice == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    from rclpy.experimental import EventsExecutor
    return EventsExecutor()


def set_realtime_priority(priority):
    """
    Put every thread of this process on SCHED_FIFO `priority` (1-99).

    Return None on success, else the one-sentence reason it could not be done.
    """
    if not 1 <= priority <= 99:
        return f'QUAD_RT_PRIORITY must be 1-99, got {priority}.'
    try:
        tids = [int(t) for t in os.listdir('/proc/self/task')]
        for tid in tids:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as exc:
        return f'cannot use SCHED_FIFO {priority}: {exc}.'
    return None


def _apply_rt_priority(node):
    value = os.environ.get('QUAD_RT_PRIORITY', '').strip()
    if not value:
        return
    try:
        reason = set_realtime_priority(int(value))
    except ValueError:
        reason = f'QUAD_RT_PRIORITY must be an integer 1-99, got {value!r}.'
    if reason:
        node.get_logger().warn(reason)
    else:
        node.get_logger().info(f'SCHED_FIFO priority {value} on every thread')


class Periodic:
    """A callback due at absolute monotonic deadlines t0 + k * period_s (k = 1, 2, ...)."""

    def __init__(self, period_s, callback):
        """Fire `callback()` every period_s [s], the first one period from now."""
        if not period_s > 0.0:
            raise ValueError(f'the period must be positive, got {period_s} s.')
        self.period_ns = int(round(period_s * 1e9))
        self.callback = callback
        self.deadline_ns = time.monotonic_ns() + self.period_ns
        self.missed = 0

    def fire(self, now_ns):
        """Run the callback and move the deadline to the next one after now_ns."""
        self.callback()
        self.deadline_ns += self.period_ns
        if self.deadline_ns <= now_ns:            # late by a whole period: skip, no burst
            skipped = (now_ns - self.deadline_ns) // self.period_ns + 1
            self.missed += skipped
            self.deadline_ns += skipped * self.period_ns


def _set_timer_slack_ns(ns):
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(29, ns, 0, 0, 0)    # PR_SET_TIMERSLACK
    except (OSError, AttributeError):
        pass                                                         # not Linux: no slack set


def _spin_periodic(executor, periodic):
    _set_timer_slack_ns(1000)
    margin_ns = int(PERIODIC_SPIN_MARGIN_S * 1e9)
    while rclpy.ok():
        now = time.monotonic_ns()
        wait = periodic.deadline_ns - now
        if wait <= 0:
            periodic.fire(now)
        elif wait > margin_ns:
            executor.spin_once(timeout_sec=min(0.1, (wait - margin_ns) * 1e-9))
        else:                                     # the tail: poll the clock, not DDS
            while time.monotonic_ns() < periodic.deadline_ns:
                pass


def spin_until_shutdown(node, periodic=None):
    """Spin `node` (and fire `periodic`, a Periodic) until Ctrl-C or shutdown, then clean up."""
    executor = make_executor()
    executor.add_node(node)
    _apply_rt_priority(node)
    gc.freeze()             # no gc.collect() first: it takes 0.1-0.2 s, the graph is waiting
    try:
        if periodic is None:
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            _spin_periodic(executor, periodic)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
