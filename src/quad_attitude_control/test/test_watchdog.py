"""The attitude watchdog's thread (when it fires, how often, a feed re-arms it); write stalls."""
import threading
import time

from quad_attitude_control.watchdog import MAX_DELAY_S, transport_delay, Watchdog, WriteStalls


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


def test_transport_delay_is_the_age_of_a_stamp_on_this_clock_and_bounded():
    assert transport_delay(0.012) == 0.012
    assert transport_delay(0.0) == 0.0
    assert transport_delay(0.05) == MAX_DELAY_S
    # Not this clock (future, a test's stamps from 1 s after the epoch, a bag played again).
    assert transport_delay(-0.001) == 0.0
    assert transport_delay(5.0) == 0.0
    assert transport_delay(1.8e9) == 0.0


def test_a_delayed_sample_counts_from_when_it_was_taken():
    # Issue 23: the last /attitude 12-23 ms late on the way put the stop 98-109 ms after it.
    def run(w, fired, done):
        w.feed(delay_s=0.15)
        t_feed = time.monotonic()
        assert done.wait(1.0)
        assert fired[0][0] - t_feed < 0.15          # 0.05 s after the arrival, not 0.2 s
        assert fired[0][1] >= 0.2 - 1e-3            # `since` counts from the sample's time
    _expiries(0.3, 0.1, run)


def test_a_sample_right_after_an_expiry_rearms_the_first_deadline():
    # The thread slept a whole timeout after an expiry: a sample that came back at once and
    # stopped again was stopped a timeout after the expiry, not timeout - lead after itself.
    def run(w, fired, done):
        w.feed()
        assert done.wait(1.0)
        w.feed()
        t_feed = time.monotonic()
        done.clear()
        assert done.wait(1.0)
        assert fired[1][0] - t_feed < 0.3           # 0.1 s after the sample, not 0.4 s
    _expiries(0.4, 0.3, run)


def test_a_write_slower_than_the_bound_is_noted_with_its_start_and_taken_once():
    stalls = WriteStalls(bound_s=0.05)
    written = []
    stalls.write(written.append, b'fast', '/esc_command')
    assert not stalls.pending() and stalls.count == 0
    before = time.time()
    stalls.write(lambda data: (time.sleep(0.12), written.append(data)), b'slow', '/esc_command')
    assert written == [b'fast', b'slow'] and stalls.pending()
    [(what, took, start)] = stalls.take()
    assert what == '/esc_command' and 0.12 <= took < 0.5 and stalls.max_s == took
    assert abs(start - before) < 0.03          # the system-clock time the write began
    assert stalls.take() == [] and not stalls.pending() and stalls.count == 1
