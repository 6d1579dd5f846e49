"""Metrics of Eqs. (38), (40)-(42) on known signals, single and batch, and the envelope."""
import math

import numpy as np
import pytest

from quad_scenarios import metrics


def test_constant_error():
    e = np.zeros((100, 3))
    e[:, 0] = math.radians(2.0)
    m = metrics.axis_metrics(e, 0.02)
    assert m['mae_deg'] == pytest.approx([2, 0, 0])
    assert m['iae_deg_s'] == pytest.approx([4.0, 0, 0])      # 2 deg * 2 s
    assert m['rmse_deg'] == pytest.approx([2, 0, 0])
    assert metrics.cost(e, 0.02) == pytest.approx(4.0)


def test_sine_rmse_and_batch_shape():
    t = np.arange(5000) * 0.002
    e = np.zeros((2, 5000, 3))
    e[0, :, 1] = np.radians(np.sin(2 * np.pi * t))
    m = metrics.axis_metrics(e, 0.002)
    assert m['rmse_deg'].shape == (2, 3)
    assert m['rmse_deg'][0, 1] == pytest.approx(1 / math.sqrt(2), rel=1e-3)
    assert m['iae_deg_s'][0, 1] == pytest.approx(10 * 2 / math.pi, rel=1e-3)
    assert metrics.cost(e, 0.002).shape == (2,)


def test_pulse_at_rest_costs_480():
    from quad_scenarios.scenario import load_scenario
    sc = load_scenario('pulse')
    r = sc.setpoints(sc.sample_times())
    assert metrics.cost(r, sc.dt) == pytest.approx(480.0)


def test_envelope_penalty():
    e = np.zeros((3, 50, 3))
    e[1, 10, 0] = np.nan
    att = np.zeros((3, 50, 3))
    att[2, :, 1] = math.radians(35.0)
    valid = metrics.in_envelope(att, 0.02)
    assert list(valid) == [True, True, False]
    j = metrics.cost(e, 0.02, valid)
    assert j[0] == 0.0 and j[1] == metrics.PENALTY_COST and j[2] == metrics.PENALTY_COST
    assert np.all(np.isfinite(j))
