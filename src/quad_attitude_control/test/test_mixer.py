"""Mixer of Eqs. (3)-(6) and the inverse motor map."""
import numpy as np

from quad_attitude_control.mixer import esc_pulse, rotor_speeds_sq

L, B, D = 0.17, 1.34e-5, 5.8e-7


def test_mixer_inverts_the_torque_convention():
    rng = np.random.default_rng(8)
    for _ in range(500):
        u1 = rng.uniform(4, 9)
        t = rng.uniform(-0.2, 0.2, 3) * np.array([1, 1, 0.3])
        s1, s2, s3, s4 = rotor_speeds_sq(u1, *t, L, B, D)
        assert np.isclose(B * (s1 + s2 + s3 + s4), u1)
        assert np.isclose(L * B * (s4 - s2), t[0])
        assert np.isclose(L * B * (s3 - s1), t[1])
        assert np.isclose(D * (s1 - s2 + s3 - s4), t[2])


def test_inverse_motor_map_is_the_steady_state():
    w = 350.0
    us = esc_pulse(w * w, D, 0.025, 0.025, 0.1, 16.8, 1000.0, 2000.0, 1000.0, 2000.0)
    duty = (us - 1000.0) / 1000.0
    assert np.isclose(0.025 * (16.8 * duty - 0.025 * w) / 0.1, D * w * w)
    assert esc_pulse(1e9, D, 0.025, 0.025, 0.1, 16.8, 1000.0, 2000.0, 1000.0, 2000.0) == 2000.0
