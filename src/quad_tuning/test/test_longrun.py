"""
Ten minutes of repeated pulses: adaptive variants settle with leakage [I-7], drift without.

The committed tuned sets adapt little (the tuner found gamma near 0 pays on this stand), so the
drift is shown on the sets tuned on 2026-12-14 (test/data, before [I-7]; roll gamma_p 7.7),
which adapt strongly: the issue measured them reaching the projection bound in 300 s.
"""
from pathlib import Path

import numpy as np
import pytest

from quad_attitude_control import params as cparams
from quad_attitude_control.paths import config_dir
from quad_scenarios.scenario import load_scenario
from quad_tuning import longrun
from quad_tuning.acceptance import without_integral
from quad_tuning.outputs import load_parameter_file

NO_LEAKAGE = {f'{a}.{k}': 0.0 for a in ('roll', 'pitch', 'yaw') for k in ('sigma_p', 'sigma_d')}


DATA = Path(__file__).resolve().parent / 'data'


def tuned(variant):
    return load_parameter_file(config_dir() / 'tuned' / f'{variant}.yaml', 'attitude_controller')


def adapting(variant):
    return load_parameter_file(DATA / f'{variant}.2026-12-14.yaml', 'attitude_controller')


def assert_settled(out):
    assert out['cycles'] == 20
    assert not out['projection_bound_reached'], out['axes']
    for axis, fig in out['axes'].items():
        for k in ('kp', 'kd'):
            drift = abs(fig[f'{k}_last_minute_drift'])
            assert drift <= 0.03 * abs(fig[f'{k}_end']) + 0.01, (axis, k, fig)
    assert out['last_vs_first'] <= 0.10, out['cycle_iae_deg_s']
    assert out['accepted']


def test_the_long_scenario_repeats_pulse():
    long, short = load_scenario('pulse_10min'), load_scenario('pulse')
    t = short.sample_times()
    assert long.n_samples == 20 * short.n_samples
    for c in (0, 7, 19):
        assert (long.setpoints(t + 30.0 * c) == short.setpoints(t)).all()
    changes = long.setpoint_changes()
    assert len(changes) == 20 * len(short.setpoint_changes())


@pytest.mark.parametrize('variant', longrun.ADAPTIVE)
def test_tuned_adaptive_gains_settle_over_ten_minutes(variant):
    assert_settled(longrun.acceptance(variant, tuned(variant)))


@pytest.mark.parametrize('mode', ['fixed', 'fuzzy'])
@pytest.mark.parametrize('variant', longrun.ADAPTIVE)
def test_strongly_adapting_gains_settle_with_the_default_leakage(variant, mode):
    assert_settled(longrun.acceptance(variant, dict(adapting(variant), lambda_mode=mode)))


@pytest.mark.parametrize('variant', longrun.ADAPTIVE)
def test_the_printed_law_drifts_and_fails_the_check(variant):
    """Zero leakage (Eqs. 21-22 as printed, fixed lambda): the check must catch the drift."""
    params = dict(adapting(variant), lambda_mode='fixed', **NO_LEAKAGE)
    out = longrun.acceptance(variant, params)
    assert not out['accepted']
    assert out['projection_bound_reached'] or out['last_vs_first'] > 0.5


# Anti-windup (issue 22, DESIGN §7): a constant 0.05 N m roll torque (centre of mass off the
# pivot) must be held for hours. Before, the I^lambda integrator reached its clamp (int_limit
# 10) after ~4.5 min and the per-cycle IAE grew 37 -> 125 deg s in every FOPID variant.
INTEGRAL_PID = {f'{a}.pid_ki': 1.0 for a in ('roll', 'pitch', 'yaw')}


def hold_offset_deg(run):
    """Mean roll error [deg] over the last 3 s (setpoint 0 from 26 s of every cycle)."""
    tail = int(round(3.0 / run['dt']))
    return float(np.degrees((run['r'][-tail:, 0] - run['y'][-tail:, 0]).mean()))


def roll_overshoot_deg(run):
    """Return per cycle the largest roll overshoot [deg] of the cycle's three 15 deg steps."""
    per = int(round(run['period_s'] / run['dt']))
    t = run['t'][:per]
    out = []
    for c in range(len(run['t']) // per):
        y = np.degrees(run['y_true'][c * per:(c + 1) * per, 0])
        out.append(max(y[(t >= 2) & (t < 8)].max() - 15.0, -15.0 - y[(t >= 12) & (t < 18)].min(),
                       y[(t >= 22) & (t < 26)].max() - 15.0))
    return np.array(out)


@pytest.mark.parametrize('scenario', ['pulse_10min_torque', 'pulse_1h_torque'])
@pytest.mark.parametrize('variant', cparams.VARIANTS)
def test_a_constant_torque_is_held_without_growth(variant, scenario):
    """Committed gains, 10 min and 1 h: every cycle within 10 % of the first, roll held."""
    params = tuned(variant)
    run = longrun.fly(variant, params, scenario)
    out = longrun.summary(run, params)
    iae = np.array(out['cycle_iae_deg_s'])
    assert out['cycles'] == (20 if scenario == 'pulse_10min_torque' else 120)
    assert out['last_vs_first'] <= 0.10, iae
    assert iae.max() <= 1.10 * iae[0], iae
    assert abs(hold_offset_deg(run)) <= 0.5     # the PID too: it has integral action now


def test_the_pid_with_integral_action_holds_a_constant_torque():
    params = dict(tuned('pid'), **INTEGRAL_PID)
    run = longrun.fly('pid', params, 'pulse_10min_torque')
    out = longrun.summary(run, params)
    assert out['last_vs_first'] <= 0.10, out['cycle_iae_deg_s']
    assert abs(hold_offset_deg(run)) <= 0.5


@pytest.mark.parametrize('variant', cparams.VARIANTS)
def test_saturating_steps_under_a_constant_torque_do_not_grow(variant):
    """
    Steps that saturate the torque, under the constant torque: no growth over 10 minutes.

    torque_limit 0.15 N m on roll and pitch: the 15 deg steps saturate the torque (3 % of the
    flight, up to 0.16 s at a time); the last cycle's overshoot and cost stay at the first's.
    """
    params = dict(tuned(variant), **{'roll.torque_limit': 0.15, 'pitch.torque_limit': 0.15})
    if variant == 'pid':
        params.update(INTEGRAL_PID)
    run = longrun.fly(variant, params, 'pulse_10min_torque')
    over = roll_overshoot_deg(run)
    assert over[-1] <= over[0] + 0.5, over
    assert longrun.summary(run, params)['last_vs_first'] <= 0.10


LARGE_TORQUE = """duration_s: 30.0
rate_hz: 50
setpoints_deg: {roll: [[0, 0]], pitch: [[0, 0]], yaw: [[0, 0]]}
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
  disturbance: {step_time_s: 1.0, step_torque_roll: %r}
"""


@pytest.mark.parametrize('variant,torque', [('it2_fopid', 0.12), ('it2_nl_fopid', 0.12),
                                            ('adaptive_it2_fopid', 0.2), ('pid', 0.2)])
def test_a_large_constant_torque_is_integrated_out_after_the_bands_hold(variant, torque,
                                                                        tmp_path):
    """
    A constant torque whose proportional-only error lies outside the band: held, then removed.

    The band holds the integral while the error is outside it, at most I_HOLD_MAX_S (8 s) in
    a row (variants.py). Without the limit the committed gains sat tilted for good: it2_fopid
    15.7 deg under 0.12 N m, adaptive_it2_fopid 9.8 deg and the PID 20.9 deg under 0.2 N m
    after 30 s (2026-12-21). Now: tilted while the band holds, level within 0.5 deg over the
    last 5 s (the adaptive sets return slowest: 6.7 deg at 10 s, 1.3 at 20 s, 0.1 at 30 s).
    """
    from quad_attitude_control.variants import I_HOLD_MAX_S
    path = tmp_path / 'large_torque.yaml'
    path.write_text(LARGE_TORQUE % torque)
    run = longrun.fly(variant, tuned(variant), str(path), seed=1000)
    t, y = run['t'], np.degrees(run['y_true'][:, 0])
    assert y[(t > 2.0) & (t < 1.0 + I_HOLD_MAX_S)].min() >= 5.0    # outside the band, held
    assert np.abs(y[t >= 25.0]).max() <= 0.5, np.abs(y[t >= 25.0]).max()


def gust_return(variant, params):
    """Fly saturating_gust; return (y roll [deg], t, undershoot below the final level [deg])."""
    run = longrun.fly(variant, params, 'saturating_gust')
    t = run['t']
    y = np.degrees(run['y_true'][:, 0])
    final = y[t >= t[-1] - 3.0].mean()
    return run, y, t, final - y[t >= 8.0].min()


@pytest.mark.parametrize('limit', ['torque_limit', 'esc_range'])
@pytest.mark.parametrize('variant', longrun.ADAPTIVE + ('it2_fopid', 'it2_nl_fopid'))
def test_the_stand_returns_from_a_saturating_gust_without_windup(variant, limit):
    """
    A gust beyond the actuators pins the stand on its stop; it returns without windup.

    saturating_gust: the gust pushes the stand onto its +35 deg stop. Windup is what the
    integral adds to the return: the undershoot below the final level exceeds that of the same
    gains without integral action (no state to wind) by less than 2.5 deg, the stand stays
    clear of the opposite stop, and it settles within 1 deg of level. (The undershoot itself
    is the gains' P/D transient from a 35 deg release: 2.3-4.1 deg without integral for the
    suite-tuned it2_fopid.) Caught: the law before the integration band (the suite-tuned sets
    slammed onto -35 deg, excess ~35 deg) and the anti-windup that froze only at
    +-torque_limit (`esc_range`, pulse-tuned sets: 3.7-6.1 deg). `esc_range`: esc_max_us 1600
    and torque_limit 2 N m, so only the mixer's ESC range (0.35 N m of roll) limits the torque.
    Not the PID: on its 0.25 rad band the suite-tuned PID (roll Ki 1.2) integrated on the way
    into the stop and its return undershot 10.6 deg (14.8 with `esc_range`) more than without
    integral; the PID re-tuned on the 0.10 rad band measures +2.3 deg on seed 1000, too close
    to 2.5 for a test on other seeds - the acceptance's windup limit (validation.yaml) judges
    it on the validation seeds before it is written (docs/controller.md).
    """
    params = tuned(variant)
    if limit == 'esc_range':
        params.update({'esc_max_us': 1600.0, 'roll.torque_limit': 2.0})
    run, y, t, under = gust_return(variant, params)
    *_, under_free = gust_return(variant, without_integral(params))
    assert y[(t >= 5.0) & (t < 11.0)].max() >= 34.0           # the gust saturates
    assert y[t >= 8.0].min() >= -20.0                         # clear of the opposite stop
    assert under - under_free <= 2.5, (under, under_free)
    assert abs(hold_offset_deg(run)) <= 1.0                  # and settles back
