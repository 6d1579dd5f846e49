"""The setpoint schedule: stamps, refusals, clamps, yaw wrap and the bounded queue."""
import math
import time

import pytest

from quad_attitude_control.setpoints import check, SetpointSchedule, wrap


def test_applies_each_setpoint_at_its_stamp_and_the_later_sent_of_equal_stamps():
    s = SetpointSchedule()
    s.add(300, (0.3, 0, 0))
    s.add(100, (0.1, 0, 0))
    s.add(300, (0.35, 0, 0))
    assert s.at(99) == (0.0, 0.0, 0.0)
    assert s.at(100)[0] == 0.1
    assert s.at(299)[0] == 0.1
    assert s.at(1000)[0] == 0.35 and len(s) == 0


def test_zero_stamp_is_now_and_clears_the_queue():
    s = SetpointSchedule()
    s.add(500, (0.2, 0, 0))
    s.add(0, (0.1, 0.1, 0))
    assert s.at(10 ** 12) == (0.1, 0.1, 0.0) and len(s) == 0


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_a_non_finite_component_refuses_the_setpoint_and_the_last_one_stays(bad):
    s = SetpointSchedule()
    s.add(0, (0.1, 0.0, 0.0))
    for i in range(3):
        value = [0.2, 0.2, 0.2]
        value[i] = bad
        assert s.add(0, value).startswith('refused')
        assert s.add(100, value).startswith('refused')
    assert s.refused == 6 and len(s) == 0 and s.at(200) == (0.1, 0.0, 0.0)


def test_roll_and_pitch_beyond_the_limit_are_clamped_with_their_sign():
    s = SetpointSchedule(max_tilt_rad=0.5)
    assert s.add(0, (1e30, -1e30, 0.0)) == 'clamped'
    assert s.at(1) == (0.5, -0.5, 0.0)
    assert s.add(0, (0.5, -0.5, 0.0)) == 'ok'
    assert s.clamped == 1


def test_yaw_is_wrapped_to_minus_pi_pi():
    s = SetpointSchedule()
    s.add(0, (0.0, 0.0, 3 * math.pi / 2))
    assert s.at(1)[2] == pytest.approx(-math.pi / 2)
    assert wrap(-math.pi) == math.pi and wrap(math.pi) == math.pi
    assert -math.pi < wrap(1e30) <= math.pi


def test_a_full_queue_keeps_the_earliest_and_counts_the_drops():
    s = SetpointSchedule(queue_max=3)
    for k in (10, 20, 30):
        s.add(k, (k * 1e-3, 0, 0))
    assert s.add(40, (0.04, 0, 0)) == 'dropped'
    assert s.add(5, (0.005, 0, 0)) == 'ok'          # 30 goes
    assert s.dropped == 2 and len(s) == 3
    assert [s.at(t)[0] for t in (5, 10, 20, 30, 40)] == [0.005, 0.01, 0.02, 0.02, 0.02]


def test_20000_far_future_setpoints_cost_little():
    s = SetpointSchedule()
    start = time.perf_counter()
    for k in range(20000):
        s.add(10 ** 18 - k, (0.1, 0, 0))
    took = time.perf_counter() - start
    assert len(s) == 1000 and s.dropped == 19000
    assert took < 5.0, took         # the re-sorted list: minutes (0.5 s failed at load 18)


def test_configure_shortens_the_queue_and_check_refuses_bad_values():
    s = SetpointSchedule()
    for k in range(10):
        s.add(k + 1, (0, 0, 0))
    s.configure(0.3, 4)
    assert len(s) == 4 and s.dropped == 6
    assert check('setpoint_queue_max', 0) and check('setpoint_queue_max', 1.5)
    assert check('setpoint_max_tilt_rad', math.nan) and check('setpoint_max_tilt_rad', True)
    assert check('setpoint_max_tilt_rad', 0.4) is None and check('setpoint_queue_max', 5) is None
