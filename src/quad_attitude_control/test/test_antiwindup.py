"""
Anti-windup against the actuator limits (DESIGN 4 steps 3 and 6, §7; variants.py).

GIVEN a held error, WHEN the torque is cut (by torque_limit or by the mixer's ESC range) in the
direction of the integrator's input, THEN the integrator stands still, and it moves again as
soon as its input would unwind it; an unsaturated integrator is never clamped.
"""
import itertools

import numpy as np
import pytest

from quad_attitude_control import variants as v
from quad_attitude_control.fractional import MS_INT1
from quad_attitude_control.mixer import mix_saturating, rotor_speeds_sq, speed_sq_at_pulse
from quad_attitude_control.packing import new_memory, new_outputs, pack_params

L, B, D = 0.17, 1.34e-5, 5.8e-7
S_MAX = speed_sq_at_pulse(2000.0, D, 0.025, 0.025, 0.1, 16.8, 1000.0, 2000.0)
U1 = 0.68 * 9.81
FUZZY = ('it2_fopid', 'it2_nl_fopid', 'adaptive_it2_fopid', 'adaptive_it2_nl_fopid')
ROLL_INT = v.MG + v.S_OPI + MS_INT1          # roll's first I^lambda integrator
ROLL_PINT = v.MG + v.S_PINT                  # roll's PID integral
ROLL_SAT = v.MG + v.S_SAT


def test_the_mixer_reports_exactly_what_it_could_not_allocate():
    """The cut x is 0 bit for bit where the axis got its torque, else requested - allocated."""
    grid = np.linspace(-1.0, 1.0, 11)
    cut = 0
    for fr, fp, fy in itertools.product(grid, grid, grid):
        cmd = (1.2 * fr, 1.2 * fp, 0.4 * fy)
        *s, xr, xp, xy = mix_saturating(U1, *cmd, L, B, D, 0.0, S_MAX)
        assert tuple(s) == rotor_speeds_sq(U1, *cmd, L, B, D, 0.0, S_MAX)
        s1, s2, s3, s4 = s
        for x, want, got, scale in ((xr, cmd[0], L * B * (s4 - s2), L * B),
                                    (xp, cmd[1], L * B * (s3 - s1), L * B),
                                    (xy, cmd[2], D * (s1 - s2 + s3 - s4), D)):
            if x == 0.0:
                assert got == pytest.approx(want, abs=1e-12)
            else:
                cut += 1
                assert scale * x == pytest.approx(want - got, abs=1e-12)
                assert abs(want - got) > 1e-6
    assert cut > 100


def _hold_error(variant, params, error, steps, M=None, P=None):
    """Step the law with a constant roll error [rad] (stand at rest); return (P, M, trace)."""
    vid, P0 = pack_params(variant, params)
    P = P0 if P is None else P
    M = new_memory(P) if M is None else M
    esc, sig = new_outputs(1)
    r = np.array([[error, 0.0, 0.0]])
    zero = np.zeros((1, 3))
    trace = []
    for _ in range(steps):
        v.law_step(vid, P, M, r, zero, zero, esc, sig)
        trace.append((M[0, ROLL_INT], M[0, ROLL_PINT], M[0, ROLL_SAT],
                      sig[0, v.SIGNAL_NAMES.index('roll.u')]))
    return P, M, np.array(trace)


def _saturating(variant, torque_limit):
    """
    Roll gains that ask for ~4.5 N m on a 0.5 rad error (the mixer can make 0.92 N m).

    kp 0.9: |v1| = 0.45, inside the integration band, so only the torque cut can stop the
    integrator here.
    """
    p = {'roll.torque_limit': torque_limit, 'roll.kp': 0.9, 'roll.k1': 10.0, 'roll.k11': 10.0,
         'roll.beta1': 1.0, 'roll.k2': 0.5, 'roll.k21': 0.5, 'roll.gamma_p': 0.0,
         'roll.gamma_d': 0.0}
    if variant == 'pid':
        p.update({'roll.pid_kp': 10.0, 'roll.pid_ki': 1.0, 'roll.pid_i_limit': 100.0})
    return p


@pytest.mark.parametrize('where', ['mixer', 'torque_limit'])
@pytest.mark.parametrize('variant', FUZZY + ('pid',))
def test_the_integrator_stops_while_the_torque_is_cut_and_unwinds_after(variant, where):
    """
    A 0.5 rad roll error asks for more torque than the limit: the integrator moves at most once.

    `mixer`: torque_limit 100 N m, so only the ESC range cuts the torque (the old rule, which
    froze only at +-torque_limit, integrated here until its clamp). `torque_limit`: 0.3 N m.
    The sign of the cut (S_SAT) is +1; a reversed error (inside the band) unwinds it at once.
    """
    col = 1 if variant == 'pid' else 0
    P, M, tr = _hold_error(variant, _saturating(variant, 100.0 if where == 'mixer' else 0.3),
                           0.5, 100)
    assert (tr[:, 2] == 1.0).all()
    # at most the first step integrates (no cut seen yet; the PID sees its own clamp at once)
    assert tr[0, col] >= 0.0
    assert (tr[1:, col] == tr[0, col]).all(), tr[:5, col]
    if where == 'torque_limit':
        assert (tr[:, 3] == 0.3).all()
    _, _, back = _hold_error(variant, {}, -0.01 if variant == 'pid' else -0.2, 3, M=M, P=P)
    assert back[0, col] < tr[-1, col]


@pytest.mark.parametrize('variant', FUZZY)
def test_an_unsaturated_integrator_is_not_clamped(variant):
    """
    A small held error for 60 s integrates past the former int_limit of 10, sample by sample.

    Holding a constant I^lambda output needs an integrator state that grows as t^(1-lambda)
    (fractional.py), so any clamp on it is reached by any constant load.
    """
    p = {'roll.kp': 2.0, 'roll.k1': 0.01, 'roll.k11': 0.01, 'roll.k2': 0.01, 'roll.k21': 0.01,
         'roll.lam': 0.5, 'roll.gamma_p': 0.0, 'roll.gamma_d': 0.0}
    _, _, tr = _hold_error(variant, p, 0.2, 3000)
    assert (tr[:, 2] == 0.0).all()
    steps = np.diff(tr[:, 0])
    assert (steps > 0.0).all() and np.ptp(steps) < 1e-9
    assert tr[-1, 0] > 10.0


@pytest.mark.parametrize('variant', FUZZY)
def test_an_integral_term_without_gain_does_not_integrate(variant):
    """k2 = 0 (k21 = k22 = 0): nothing to hold, so no state that a later re-tune would kick."""
    p = {'roll.k2': 0.0, 'roll.k21': 0.0, 'roll.k22': 0.0, 'roll.gamma_p': 0.0}
    _, _, tr = _hold_error(variant, p, 0.2, 50)
    assert (tr[:, 0] == 0.0).all()


@pytest.mark.parametrize('variant', FUZZY)
def test_the_integrator_stands_still_outside_the_integration_band(variant):
    """
    A held error beyond the band (|Kp e| >= I_BAND) with the torque far from any limit.

    A stand pinned on its stop by a gust: the actuators are not saturated, the error is large
    and constant. Integrating there wound the suite-tuned sets into a slam onto the opposite
    stop (saturating_gust); the band holds I^lambda while the error is outside it, and the same
    gains integrate sample by sample once the error is back inside.
    """
    p = {'roll.kp': 2.0, 'roll.k1': 0.01, 'roll.k11': 0.01, 'roll.k2': 0.01, 'roll.k21': 0.01,
         'roll.lam': 0.5, 'roll.gamma_p': 0.0, 'roll.gamma_d': 0.0}
    e_out = 1.01 * v.I_BAND / 2.0                # |v1| just outside the band
    P, M, tr = _hold_error(variant, p, e_out, 200)
    assert (tr[:, 2] == 0.0).all()               # no torque cut: the band alone holds
    assert (tr[:, 0] == 0.0).all(), tr[:5, 0]
    _, _, back = _hold_error(variant, {}, 0.99 * v.I_BAND / 2.0, 50, M=M, P=P)
    assert (np.diff(back[10:, 0]) > 0.0).all() and back[-1, 0] > 0.0


def test_the_pid_integral_stands_still_outside_its_band():
    """The PID's band, |e| >= I_BAND_RAD: the suite-tuned PID wound 15.6 deg without it."""
    from quad_attitude_control.pid import I_BAND_RAD
    p = {'roll.pid_kp': 0.1, 'roll.pid_ki': 0.1, 'roll.pid_kd': 0.0, 'roll.pid_i_limit': 100.0}
    P, M, tr = _hold_error('pid', p, 1.01 * I_BAND_RAD, 100)
    assert (tr[:, 2] == 0.0).all() and (np.abs(tr[:, 3]) < 0.1).all()   # far from any limit
    assert (tr[:, 1] == 0.0).all(), tr[:5, 1]
    _, _, back = _hold_error('pid', {}, 0.99 * I_BAND_RAD, 20, M=M, P=P)
    assert (np.diff(back[:, 1]) > 0.0).all() and back[0, 1] > 0.0


# samples of I_HOLD_MAX_S at the default 50 Hz (at most 60 s: a law without the limit fails)
_STEPS_HELD = int(round(min(v.I_HOLD_MAX_S, 60.0) * 50))


@pytest.mark.parametrize('variant', FUZZY + ('pid',))
def test_the_band_holds_for_at_most_i_hold_max_s_in_a_row(variant):
    """
    An error held outside the band longer than I_HOLD_MAX_S: held that long, integrated after.

    A gust and a constant torque look alike until time tells them apart. Held for good (the
    band without a time limit), a constant torque whose proportional-only error lies outside the
    band left the stand tilted for good (committed it2_fopid at 15.7 deg under 0.12 N m). A
    return inside the band restarts the count: the next excursion is held as long again.
    """
    from quad_attitude_control.pid import I_BAND_RAD
    if variant == 'pid':
        p = {'roll.pid_kp': 0.1, 'roll.pid_ki': 0.1, 'roll.pid_kd': 0.0,
             'roll.pid_i_limit': 100.0}
        e_out, e_in, col = 1.01 * I_BAND_RAD, 0.99 * I_BAND_RAD, 1
    else:
        p = {'roll.kp': 2.0, 'roll.k1': 0.01, 'roll.k11': 0.01, 'roll.k2': 0.01,
             'roll.k21': 0.01, 'roll.lam': 0.5, 'roll.gamma_p': 0.0, 'roll.gamma_d': 0.0}
        e_out, e_in, col = 1.01 * v.I_BAND / 2.0, 0.99 * v.I_BAND / 2.0, 0
    P, M, tr = _hold_error(variant, p, e_out, _STEPS_HELD + 50)
    assert (tr[:, 2] == 0.0).all()               # no torque cut: only the band acts
    assert (tr[:_STEPS_HELD - 1, col] == 0.0).all(), 'integrated inside the hold time'
    assert (np.diff(tr[_STEPS_HELD + 1:, col]) > 0.0).all(), 'still held after the hold time'
    # back inside the band once, then out again: held again from the start of the count
    _, _, back = _hold_error(variant, {}, e_in, 1, M=M, P=P)
    _, _, again = _hold_error(variant, {}, e_out, 20, M=M, P=P)
    assert (again[:, col] == back[-1, col]).all()
