"""The tracking guard's rule (quad_scenarios.tracking_guard), pure."""
import math

import numpy as np

from quad_scenarios.tracking_guard import first_loss, TrackingGuard

DT = 0.02


def test_decaying_steps_pass_and_a_limit_cycle_is_caught():
    t = np.arange(0, 20, DT)
    r = np.zeros((len(t), 3))
    y = np.zeros((len(t), 3))
    # 40 deg steps every 0.4 s, the error decaying with a 0.1 s time constant: tracked
    r[:, 0] = np.radians(20.0) * np.sign(np.sin(2 * np.pi * t / 0.8))
    y[:, 0] = r[:, 0] - np.radians(40.0) * np.exp(-(t % 0.4) / 0.1)
    assert first_loss(t, r, y) is None
    # a +-150 deg yaw limit cycle at 1 Hz: never above 60 deg for 1 s in one stretch, caught
    y[:, 2] = np.radians(150.0) * np.sin(2 * np.pi * t)
    reason = first_loss(t, r, y)
    assert reason and reason.startswith('tracking lost: yaw error')


def test_yaw_error_wraps_and_nan_is_not_an_error():
    guard = TrackingGuard(bound_deg=60.0, hold_s=0.5, window_s=2.0)
    for k in range(200):         # setpoint 179 deg, attitude -179 deg: 2 deg apart
        assert guard.update(k * DT, (0.0, 0.0, math.radians(179.0)),
                            (math.nan, 0.0, math.radians(-179.0))) is None
