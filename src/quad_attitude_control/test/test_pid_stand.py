"""The PID preset on a model of the stand: 15 deg pulses at 50 Hz with one sample of delay."""
import math
from pathlib import Path

import numpy as np
import yaml

from quad_attitude_control.law import AttitudeLaw

PRESET = Path(__file__).resolve().parents[3] / 'config' / 'controller' / 'pid.yaml'
INERTIA = np.array([0.007, 0.007, 0.012])
L, B, D, J_R = 0.17, 1.34e-5, 5.8e-7, 5.6e-5
K_TM, K_EM, R_M, V_BAT = 0.025, 0.025, 0.1, 16.8


def stand(law, setpoint, seconds=30.0):
    """Simulate the stand model: DC motors, rigid body, 1 kHz Euler; return t, r, y histories."""
    ts, sub = 0.02, 20
    dt = ts / sub
    w = np.full(4, 352.8)
    th, om = np.zeros(3), np.zeros(3)
    delayed = (th.copy(), om.copy())
    t_hist, r_hist, y_hist = [], [], []
    for k in range(int(seconds / ts)):
        t = k * ts
        r = setpoint(t)
        esc = law.step(r, delayed[0], delayed[1])[0]
        delayed = (th.copy(), om.copy())
        duty = (esc - 1000.0) / 1000.0
        for _ in range(sub):
            w = w + dt * (K_TM * (V_BAT * duty - K_EM * w) / R_M - D * w * w) / J_R
            w = np.maximum(w, 0.0)
            s = w * w
            tau = np.array([L * B * (s[3] - s[1]), L * B * (s[2] - s[0]),
                            D * (s[0] - s[1] + s[2] - s[3])])
            om = om + dt * tau / INERTIA
            th = th + dt * om
        t_hist.append(t)
        r_hist.append(r)
        y_hist.append(th.copy())
    return np.array(t_hist), np.array(r_hist), np.array(y_hist)


def pulses(t):
    """Return the setpoint: roll and pitch at 15 deg from 2 s to 6 s of every 10 s, yaw 0."""
    on = math.radians(15.0) if 2.0 <= t % 10.0 < 6.0 else 0.0
    return np.array([on, on, 0.0])


def test_pid_preset_tracks_15_degree_pulses():
    params = yaml.safe_load(PRESET.read_text())['attitude_controller']['ros__parameters']
    law = AttitudeLaw(params['variant'], params)
    t, r, y = stand(law, pulses)
    err = np.degrees(np.abs(r - y))
    phase = t % 10.0
    since_edge = np.where(phase < 2.0, phase + 4.0,
                          np.where(phase < 6.0, phase - 2.0, phase - 6.0))
    # Within 1 deg of a 15 deg step after 1 s, within 0.3 deg after 3 s; overshoot < 25 %.
    assert np.all(err[since_edge >= 1.0, :2] < 1.0), err[since_edge >= 1.0, :2].max()
    assert np.all(err[since_edge >= 3.0, :2] < 0.3), err[since_edge >= 3.0, :2].max()
    assert np.max(np.degrees(y[:, :2])) < 15.0 * 1.25
    assert np.all(err[:, 2] < 0.5)
