"""Mixer of Eqs. (3)-(6) and the inverse motor map."""
import numpy as np

import itertools

import pytest

from quad_attitude_control.mixer import esc_pulse, rotor_speeds_sq, speed_sq_at_pulse

L, B, D = 0.17, 1.34e-5, 5.8e-7
S_MAX = speed_sq_at_pulse(2000.0, D, 0.025, 0.025, 0.1, 16.8, 1000.0, 2000.0)
U1 = 0.68 * 9.81


def unconstrained(u1, t_roll, t_pitch, t_yaw):
    """Eqs. (3)-(6) solved without limits (the mixer before desaturation, unclipped)."""
    a, y = u1 / B, t_yaw / D
    r, p = t_roll / (L * B), t_pitch / (L * B)
    s13, s24 = 0.5 * (a + y), 0.5 * (a - y)
    return 0.5 * (s13 - p), 0.5 * (s24 - r), 0.5 * (s13 + p), 0.5 * (s24 + r)


def produced(s):
    """Return (thrust, roll, pitch, yaw) of rotor speeds squared s1..s4."""
    s1, s2, s3, s4 = s
    return B * (s1 + s2 + s3 + s4), L * B * (s4 - s2), L * B * (s3 - s1), D * (s1 - s2 + s3 - s4)


def test_mixer_inverts_the_torque_convention():
    rng = np.random.default_rng(8)
    for _ in range(500):
        u1 = rng.uniform(4, 9)
        t = rng.uniform(-0.2, 0.2, 3) * np.array([1, 1, 0.3])
        s1, s2, s3, s4 = rotor_speeds_sq(u1, *t, L, B, D, 0.0, S_MAX)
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


def test_full_scale_pulse_maps_back_to_its_speed():
    assert esc_pulse(S_MAX, D, 0.025, 0.025, 0.1, 16.8, 1000.0, 2000.0, 1000.0, 2000.0) == \
        pytest.approx(2000.0, abs=1e-9)
    assert speed_sq_at_pulse(1000.0, D, 0.025, 0.025, 0.1, 16.8, 1000.0, 2000.0) == 0.0


def test_desaturation_keeps_roll_and_pitch_exact_over_the_torque_box():
    """
    On a grid over the torque-limit box (roll, pitch +-0.5, yaw +-0.2 N m, hover thrust).

    Inside the ESC range: roll and pitch exactly as commanded wherever they are feasible;
    thrust exactly wherever roll/pitch leave room for it (yaw given up first); everything
    exactly, and bit for bit the unconstrained solution, where the whole command is feasible.
    """
    grid = np.linspace(-1.0, 1.0, 21)
    clipped = 0
    for fr, fp, fy in itertools.product(grid, grid, grid):
        cmd = (0.5 * fr, 0.5 * fp, 0.2 * fy)
        s = rotor_speeds_sq(U1, *cmd, L, B, D, 0.0, S_MAX)
        assert all(0.0 <= x <= S_MAX for x in s)
        thrust, roll, pitch, yaw = produced(s)
        assert roll == pytest.approx(cmd[0], abs=1e-12)
        assert pitch == pytest.approx(cmd[1], abs=1e-12)
        free = unconstrained(U1, *cmd)
        if all(0.0 <= x <= S_MAX for x in free):
            assert s == free
            continue
        clipped += 1
        rr, pp = abs(cmd[0]) / (L * B), abs(cmd[1]) / (L * B)
        if rr + pp <= U1 / B <= 4.0 * S_MAX - rr - pp:      # thrust the pairs can still make
            assert thrust == pytest.approx(U1, rel=1e-12)
        assert abs(yaw) <= abs(cmd[2]) + 1e-12 and yaw * cmd[2] >= 0.0
    assert clipped > 0.3 * 21 ** 3        # the old mixer clipped 36 % of the box


def test_the_issue_example_gives_up_yaw_only():
    """(-0.5, -0.5, -0.2) N m at hover: before, (-0.5, -0.337, -0.159) N m and 7.63 N."""
    thrust, roll, pitch, yaw = produced(rotor_speeds_sq(U1, -0.5, -0.5, -0.2, L, B, D, 0.0,
                                                        S_MAX))
    assert (roll, pitch) == (pytest.approx(-0.5), pytest.approx(-0.5))
    assert thrust == pytest.approx(U1)
    assert -0.2 < yaw < 0.0


def test_infeasible_roll_is_reduced_not_reversed():
    s = rotor_speeds_sq(U1, 5.0, 0.0, 0.0, L, B, D, 0.0, S_MAX)
    _, roll, pitch, _ = produced(s)
    assert roll == pytest.approx(L * B * S_MAX) and pitch == pytest.approx(0.0, abs=1e-12)
