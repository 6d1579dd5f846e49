"""
Body rates and Euler rates (interface.euler_to_body_rates / body_to_euler_rates).

A gyro fixed to the stand reads body rates (p, q, r); /attitude carries the Euler rates the
controller's e-dot takes (issue 24: serial_bridge published the board's body rates, and at
15 deg of roll every pitch edge reached the yaw axis as 0.26 x the pitch rate).
"""
import math

import numpy as np

from quad_attitude_control import interface as itf

DEG = math.pi / 180.0


def _rotation(roll, pitch, yaw):
    """Return R = Rz(yaw) Ry(pitch) Rx(roll): body axes to the stand's base (ZYX, REP 103)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def _body_rates_by_difference(angles, rates, h=1e-6):
    """Return the body rates of R^T dR/dt (central difference): the definition, not Eq. form."""
    a = np.asarray(angles)
    w = np.asarray(rates)
    dr = (_rotation(*(a + h * w)) - _rotation(*(a - h * w))) / (2.0 * h)
    skew = _rotation(*a).T @ dr
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def test_body_rates_are_what_a_gyro_on_the_stand_reads():
    """GIVEN attitudes and Euler rates WHEN converted THEN they match R^T dR/dt, both ways."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        roll, pitch = rng.uniform(-35.0, 35.0, 2) * DEG
        yaw = rng.uniform(-math.pi, math.pi)
        rates = rng.uniform(-3.0, 3.0, 3)
        body = itf.euler_to_body_rates(roll, pitch, *rates)
        np.testing.assert_allclose(body, _body_rates_by_difference((roll, pitch, yaw), rates),
                                   atol=1e-7)
        np.testing.assert_allclose(itf.body_to_euler_rates(roll, pitch, *body), rates,
                                   atol=1e-12)


def test_a_pitch_edge_at_roll_reaches_the_yaw_gyro():
    """
    GIVEN 15 deg roll and pitch WHEN pitch moves at 1 rad/s THEN the yaw gyro reads it.

    It reads -sin(15 deg) rad/s; the Euler rates recovered from the gyro have no yaw.
    """
    body = itf.euler_to_body_rates(15 * DEG, 15 * DEG, 0.0, 1.0, 0.0)
    assert math.isclose(body[2], -math.sin(15 * DEG), rel_tol=1e-12)
    droll, dpitch, dyaw = itf.body_to_euler_rates(15 * DEG, 15 * DEG, *body)
    assert abs(droll) < 1e-12 and math.isclose(dpitch, 1.0) and abs(dyaw) < 1e-12


def test_level_stand_rates_are_equal():
    """GIVEN a level stand WHEN converted THEN body and Euler rates are the same numbers."""
    assert itf.euler_to_body_rates(0.0, 0.0, 0.1, -0.2, 0.3) == (0.1, -0.2, 0.3)
    assert itf.body_to_euler_rates(0.0, 0.0, 0.1, -0.2, 0.3) == (0.1, -0.2, 0.3)
