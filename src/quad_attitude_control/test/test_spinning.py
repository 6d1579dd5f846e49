"""The spin loop's periodic deadlines and the real-time priority request (spinning.py)."""
import time

import pytest
from quad_attitude_control.spinning import Periodic, set_realtime_priority


def test_periodic_deadlines_are_absolute_and_a_late_one_is_skipped_not_bursted():
    fired = []
    p = Periodic(0.02, lambda: fired.append(1))
    first = p.deadline_ns
    assert 0 < first - time.monotonic_ns() <= 20_000_000
    p.fire(first + 1_000)                         # on time: the next deadline is one period on
    assert p.deadline_ns == first + 20_000_000 and p.missed == 0
    p.fire(first + 75_000_000)                    # served 55 ms late: +40 and +60 ms skipped
    assert p.deadline_ns == first + 80_000_000 and p.missed == 2
    assert len(fired) == 2                        # one call per fire, no burst
    assert (p.deadline_ns - first) % p.period_ns == 0


def test_periodic_refuses_a_non_positive_period():
    with pytest.raises(ValueError, match='period'):
        Periodic(0.0, lambda: None)


def test_realtime_priority_out_of_range_gives_a_reason():
    assert 'QUAD_RT_PRIORITY must be 1-99' in set_realtime_priority(0)
    assert 'QUAD_RT_PRIORITY must be 1-99' in set_realtime_priority(100)
