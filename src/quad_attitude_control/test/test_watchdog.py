"""The attitude watchdog's thread: when it fires, how often, and that a feed re-arms it."""
import threading
import time

from quad_attitude_control.watchdog import Watchdog


def _expiries(timeout_s, lead_s, run):
    fired = []
    done = threading.Event()

    def on_expire(since):
        fired.append((time.monotonic(), since))
        done.set()
    w = Watchdog(timeout_s, on_expire, lead_s=lead_s)
    w.start()
    try:
        run(w, fired, done)
    finally:
        w.close()
    return fired


def test_silent_until_fed_then_fires_lead_early_and_repeats_every_timeout():
    def run(w, fired, done):
        time.sleep(0.15)
        assert not fired
        w.feed()
        t_feed = time.monotonic()
        assert done.wait(1.0)
        assert 0.08 - 1e-3 <= fired[0][0] - t_feed < 0.2
        assert not w.expired() or fired
        time.sleep(0.25)
        assert w.expired()
        times = [t for t, _ in fired]
        assert len(times) >= 3
        assert min(b - a for a, b in zip(times, times[1:])) >= 0.1 - 1e-3
    _expiries(0.1, 0.02, run)


def test_feeding_keeps_it_quiet_and_clears_expired():
    def run(w, fired, done):
        w.feed()
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            w.feed()
            time.sleep(0.01)
        assert not fired and not w.expired()
    _expiries(0.1, 0.02, run)


def test_close_ends_the_thread_and_nothing_fires_after():
    fired = []
    w = Watchdog(0.05, fired.append, lead_s=0.0)
    w.start()
    w.feed()
    w.close()
    time.sleep(0.1)
    assert not fired and not w._thread.is_alive()
