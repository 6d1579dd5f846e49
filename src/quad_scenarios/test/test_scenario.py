"""Scenario files: the default pulse profile, setpoint sampling, breakpoints and bad files."""
import math

import numpy as np
import pytest

from quad_scenarios.scenario import load_scenario, ScenarioError


def test_pulse_profile():
    sc = load_scenario('pulse')
    assert sc.duration_s == 30.0 and sc.rate_hz == 50 and sc.n_samples == 1500
    r = np.degrees(sc.setpoints(np.array([0.0, 1.99, 2.0, 7.99, 8.0, 12.0, 22.5, 29.9])))
    assert np.allclose(r[:, 0], [0, 0, 15, 15, 0, -15, 15, 0])
    assert np.allclose(np.degrees(sc.setpoints(np.array([4.0, 14.0, 24.0])))[:, 1], [15, -15, 15])
    assert np.all(r[:, 2] == 0)


def test_setpoint_changes_are_the_breakpoints():
    sc = load_scenario('pulse')
    changes = sc.setpoint_changes()
    times = [t for t, _ in changes]
    assert times[0] == 0.0 and times == sorted(times) and 2.0 in times and 28.0 in times
    for t, r in changes:
        assert np.allclose(r, sc.setpoints(np.array([t]))[0])
    # Sampling the breakpoint schedule piecewise reproduces setpoints(t) everywhere.
    t = sc.sample_times()
    idx = np.searchsorted(times, t + 1e-9, side='right') - 1
    assert np.allclose(np.array([r for _, r in changes])[idx], sc.setpoints(t))


def test_plant_options():
    hold = load_scenario('hold')
    assert hold.plant['initial.roll'] == pytest.approx(math.radians(10))
    dist = load_scenario('disturbance_step')
    assert dist.plant['disturbance.step_time_s'] == 5.0
    assert dist.plant_params({'sensor.noise': False, 'x': 1})['x'] == 1


@pytest.mark.parametrize('text, match', [
    ('duration_s: -1\n', 'positive'),
    ('duration_s: 5\nsetpoints_deg: {roll: [[0, 50]]}\n', '35 deg'),
    ('duration_s: 5\nsetpoints_deg: {roll: [[1, 0], [0, 5]]}\n', 'increase'),
    ('duration_s: 5\nfoo: 1\n', 'unknown key'),
    ('duration_s: 5\nplant: {disturbance: {step_torque_roll: 99}}\n', 'outside'),
    ('duration_s: [5\n', 'not valid YAML'),
])
def test_bad_files_raise_one_sentence(tmp_path, text, match):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_scenario(str(path))


def test_missing_scenario_names_the_choices():
    with pytest.raises(ScenarioError, match='pulse'):
        load_scenario('no_such_scenario')
