"""
The host time of a telemetry sample from the board's clock (clock_map.ClockMap), pure.

GIVEN frames sampled every 20 ms on the board's clock WHEN some arrive late or several at once
(a batch read after the bridge woke late) THEN their stamps stay 20 ms apart, never later than
their receipt; a board clock that runs slow is followed; a board restart starts over.
"""
from quad_serial_bridge.clock_map import ClockMap

MS = 1_000_000
OFFSET = 5_000 * MS          # host time when the board's clock read 0


def _stamps(clock, batches):
    """Feed reads [(receipt ms, [board ms, ...])]; return (stamps, receipts) in ns."""
    stamps, receipts = [], []
    for receipt, boards in batches:
        for b in boards:
            clock.observe(b * MS, OFFSET + receipt * MS)
        stamps += [clock.stamp_ns(b * MS) for b in boards]
        receipts += [OFFSET + receipt * MS] * len(boards)
    return stamps, receipts


def test_a_batch_of_queued_frames_keeps_the_sample_grid():
    # samples every 20 ms arrive 1-3 ms later, except 4..8, read together at 161 ms
    reads = [(k * 20 + 1 + k % 3, [k * 20]) for k in range(4)]
    reads += [(161, [80, 100, 120, 140, 160])] + [(k * 20 + 2, [k * 20]) for k in range(9, 60)]
    stamps, receipts = _stamps(ClockMap(), reads)
    steps = [(b - a) / MS for a, b in zip(stamps, stamps[1:])]
    assert all(abs(s - 20) <= 1.0 for s in steps), steps
    assert all(s <= r for s, r in zip(stamps, receipts))


def test_a_first_read_of_old_frames_takes_the_newest_one():
    # the bridge opens the port on 6 frames queued since 0 ms: the newest tells the offset
    stamps, _ = _stamps(ClockMap(), [(101, [0, 20, 40, 60, 80, 100])])
    assert [(s - OFFSET) / MS for s in stamps] == [1, 21, 41, 61, 81, 101]


def test_receipt_stamps_would_have_put_two_samples_on_one_slot():
    # what the bridge did before: stamp = receipt; a batch collapses onto one grid slot
    receipts = [k * 20 + 1 for k in range(4)] + [161] * 5 + [k * 20 + 2 for k in range(9, 20)]
    slots = [round(r / 20) for r in receipts]
    assert len(set(slots)) < len(slots)


def test_a_slow_board_clock_is_followed_and_a_restart_starts_over():
    clock = ClockMap()
    slow = 0.995                  # the board's clock runs 0.5 % slow
    for k in range(3000):        # 60 s
        board = int(k * 20 * MS * slow)
        clock.observe(board, OFFSET + k * 20 * MS + 1 * MS)
    stamp = clock.stamp_ns(board)
    assert 0 <= (OFFSET + 2999 * 20 * MS + 1 * MS) - stamp <= 6 * MS, 'early by <= 0.5 % x 1 s'
    clock.observe(5 * MS, OFFSET + 70_000 * MS)
    assert clock.stamp_ns(5 * MS) == OFFSET + 70_000 * MS
