"""Physics of the stand model: rest, torque, motor time constant, hover, stops, yaw, RK4 order."""
import math

import numpy as np
import pytest

from quad_plant_sim import model, sensor
from quad_plant_sim.disturbance import disturbance_at, pack_disturbance
from quad_plant_sim.params import PLANT_INDEX as P
from quad_plant_sim.stand import Stand

QUIET = {'sensor.noise': False, 'sensor.delay_samples': 0}
NO_FRICTION = {'stand.coulomb_friction_roll': 0.0, 'stand.coulomb_friction_pitch': 0.0,
               'stand.coulomb_friction_yaw': 0.0, 'stand.viscous_friction_roll': 0.0,
               'stand.viscous_friction_pitch': 0.0, 'stand.viscous_friction_yaw': 0.0,
               'model.aero_drag_roll': 0.0, 'model.aero_drag_pitch': 0.0,
               'model.aero_drag_yaw': 0.0}


def test_rest_with_equal_motors_stays_at_rest():
    stand = Stand(QUIET)
    hover = stand.hover_esc_us()[0]
    for _ in range(500):
        stand.advance([hover] * 4)
    assert np.max(np.abs(stand.true_attitude())) < 1e-12
    assert np.max(np.abs(stand.true_rates())) < 1e-12


def test_known_torque_gives_ix_phi_ddot():
    # Motors off, a disturbance torque only: Ix φ̈ = τ for small angles (no friction or drag).
    params = dict(QUIET, **NO_FRICTION, **{'disturbance.step_time_s': 0.0,
                                           'disturbance.step_torque_roll': 0.01})
    stand = Stand(params)
    stand.advance([1000.0] * 4, duration_s=0.1)
    phi = stand.true_attitude()[0, 0]
    expected = 0.5 * 0.01 / 0.007 * 0.1 ** 2
    assert phi == pytest.approx(expected, rel=1e-9)


def test_motor_torque_convention():
    # ω4 > ω2 rolls positive, ω3 > ω1 pitches positive, ω1 + ω3 > ω2 + ω4 yaws positive (Eqs. 4-6).
    stand = Stand(QUIET, n=3)
    base = stand.hover_esc_us()[0]
    esc = np.full((3, 4), base)
    esc[0, 3] += 50
    esc[1, 2] += 50
    esc[2, [0, 2]] += 50
    stand.advance(esc, duration_s=0.1)
    att = stand.true_attitude()
    assert att[0, 0] > 1e-3 and att[1, 1] > 1e-3 and att[2, 2] > 1e-4


def test_motor_time_constant_matches_table2():
    # J_r R_m / (K_tm K_em) = 5.6e-5 * 0.1 / 0.025**2 = 8.96 ms; no rotor drag: pure first order.
    params = dict(QUIET, **{'model.drag_constant': 1e-10})
    stand = Stand(params)
    stand.advance([1500.0] * 4, duration_s=0.5)
    w_final = stand.rotor_speeds()[0, 0]
    stand.reset()
    stand.advance([1500.0] * 4, n_substeps=9)          # 9 ms ≈ one time constant
    w9 = stand.rotor_speeds()[0, 0]
    tau = -0.009 / math.log(1.0 - w9 / w_final)
    assert tau == pytest.approx(5.6e-5 * 0.1 / 0.025 ** 2, rel=0.01)


def test_hover_throttle_gives_mg():
    stand = Stand(QUIET)
    stand.advance(stand.hover_esc_us(), duration_s=1.0)
    thrust = np.empty(1)
    model.total_thrust(stand.Pp, stand.X, thrust)
    assert thrust[0] == pytest.approx(0.68 * 9.81, rel=1e-6)


def test_hard_stops_hold():
    stand = Stand(QUIET)
    hover = stand.hover_esc_us()[0]
    for _ in range(100):
        stand.advance([hover - 100, hover, hover + 100, hover + 100])
    att = stand.true_attitude()[0]
    assert att[0] == pytest.approx(math.radians(35.0))
    assert att[1] == pytest.approx(math.radians(35.0))
    assert stand.true_rates()[0, 0] == 0.0 and stand.true_rates()[0, 1] == 0.0
    assert stand.X[0, model.X_STOP_TIME] > 1.5


def test_yaw_wraps():
    stand = Stand(dict(QUIET, **{'initial.yaw': 3.1}))
    hover = stand.hover_esc_us()[0]
    yaws = []
    for _ in range(200):
        stand.advance([hover + 80, hover - 80, hover + 80, hover - 80])
        yaws.append(stand.true_attitude()[0, 2])
    yaws = np.array(yaws)
    assert np.all(yaws > -math.pi) and np.all(yaws <= math.pi)
    assert np.any(np.diff(yaws) < -math.pi)     # crossed +π and came back at −π
    assert model.wrap_angle(math.pi) == math.pi and model.wrap_angle(-math.pi) == math.pi


def _run(h, steps=25):
    params = dict(QUIET, **{'integration.substep_s': h, 'initial.roll': 0.1})
    stand = Stand(params)
    hover = stand.hover_esc_us()[0]
    for k in range(steps):
        d = 30.0 * math.sin(0.5 * k)
        stand.advance([hover - d, hover + d, hover + 0.5 * d, hover - 0.7 * d])
    return np.concatenate([stand.true_attitude()[0], stand.true_rates()[0]])


def test_rk4_fourth_order():
    a, b, c = _run(0.004), _run(0.002), _run(0.001)
    ratio = np.linalg.norm(a - b) / np.linalg.norm(b - c)
    assert 12.0 < ratio < 20.0, ratio


def test_batch_equals_single_runs():
    rel = {'uncertainty.relative': 0.2}
    batch = Stand(rel, n=5, seed=3)
    rng = np.random.default_rng(0)
    esc = 1500 + 100 * rng.standard_normal((40, 5, 4))
    out = []
    for k in range(40):
        batch.advance(esc[k])
        out.append(batch.measure()[0])
    for i in range(5):
        single = Stand(rel, n=1, seed=3, first=i)
        single.Pp = batch.Pp[i:i + 1].copy()     # the uncertainty draw of candidate i
        for k in range(40):
            single.advance(esc[k, i])
            assert np.array_equal(single.measure()[0][0], out[k][i])


def test_deterministic_with_seed_and_noise_off():
    def trace(params, seed):
        stand = Stand(params, seed=seed)
        return np.array([(stand.advance([1540, 1560, 1540, 1560]), stand.measure()[0])[1]
                         for _ in range(50)])
    assert np.array_equal(trace({}, 7), trace({}, 7))
    assert not np.array_equal(trace({}, 7), trace({}, 8))
    assert np.array_equal(trace(QUIET, 7), trace(QUIET, 8))


def test_sensor_delay_is_one_sample():
    stand = Stand({'sensor.noise': False})
    hover = stand.hover_esc_us()[0]
    prev = stand.true_attitude()[0]
    for _ in range(20):
        stand.advance([hover, hover, hover, hover + 40])
        att, _ = stand.measure()
        assert np.allclose(att[0], prev)
        prev = stand.true_attitude()[0]


def test_disturbance_schedule():
    dp = pack_disturbance({'disturbance.step_time_s': 1.0, 'disturbance.step_torque_yaw': 0.2,
                           'disturbance.gust_start_s': 2.0, 'disturbance.gust_duration_s': 1.0,
                           'disturbance.gust_torque_roll': 0.1})
    out = np.empty((1, 3))
    disturbance_at(dp, 0.5, out)
    assert np.all(out == 0.0)
    disturbance_at(dp, 2.5, out)
    assert out[0, 0] == pytest.approx(0.1) and out[0, 2] == pytest.approx(0.2)


def test_uncertainty_changes_only_listed_constants():
    pp = model.pack_plant({}, 4)
    qq = model.perturb_plant(pp, 0.1, seed=1)
    assert np.all(np.abs(qq[:, P['model.ixx']] / pp[:, P['model.ixx']] - 1) <= 0.1)
    assert not np.allclose(qq[:, P['model.ixx']], pp[:, P['model.ixx']])
    assert np.array_equal(qq[:, P['model.arm_length']], pp[:, P['model.arm_length']])


def test_bad_parameter_is_one_sentence():
    with pytest.raises(ValueError, match='outside'):
        model.pack_plant({'model.ixx': -1.0})
    with pytest.raises(ValueError, match='Unknown plant parameter'):
        model.pack_plant({'model.ixxx': 1.0})


def test_nan_command_is_safe():
    stand = Stand(QUIET)
    stand.advance([float('nan')] * 4)
    assert np.all(np.isfinite(stand.X))


def _resting_on_friction():
    # Random commands, then equal ones: the stand comes to rest held by pivot friction, so its
    # rates decay geometrically towards zero (through the subnormal range without the flush).
    stand = Stand()
    rng = np.random.default_rng(1)
    for _ in range(3000):
        stand.advance(1100.0 + 600.0 * rng.random(4))
    return stand


def test_step_equals_advance_then_measure():
    a, b = _resting_on_friction(), _resting_on_friction()
    rng = np.random.default_rng(2)
    for _ in range(500):
        esc = 1100.0 + 600.0 * rng.random((1, 4))
        a.advance(esc)
        att, rates = a.measure()
        att2, rates2 = b.step(esc)
        assert np.array_equal(att, att2) and np.array_equal(rates, rates2)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.S, b.S)


def test_decaying_rates_are_flushed_not_subnormal():
    # A subnormal state made every plant step ~10x slower (135 us instead of 14 us measured);
    # the kernels flush them to zero (quad_attitude_control.fpenv) and leave the caller's
    # floating-point mode as it was.
    stand = _resting_on_friction()
    for _ in range(5000):
        stand.advance([1400.0] * 4)
        stand.measure()
    tiny = np.finfo(np.float64).tiny
    x = np.abs(stand.X)
    assert np.all((x == 0.0) | (x >= tiny)), stand.X
    assert np.min(x[x > 0.0]) < 1e-290       # the decay did reach the bottom of the range
    assert np.float64(1e-310) * np.float64(0.5) > 0.0     # no flush left on this thread


def test_noise_table_is_the_stands_own_draws():
    # The tuner draws one table for a batch seeded alike; it must be the draws every stand of
    # it makes, sample by sample, and applying it must give the sensor's sample bit for bit.
    stand, copy = Stand({}, seed=11), Stand({}, seed=11)
    table = sensor.noise_table(stand.Pp, stand.rng, 300)
    assert np.array_equal(stand.rng, copy.rng)           # the table does not advance the stand
    assert np.all(np.abs(table) < 6.0) and abs(np.mean(table)) < 0.1
    assert 0.9 < np.std(table) < 1.1
    hover = stand.hover_esc_us()[0]
    for k in range(300):
        esc = [hover + 30.0 * math.sin(0.1 * k), hover, hover - 20.0, hover]
        stand.advance(esc)
        copy.advance(esc)
        att, rates = stand.measure()
        att2, rates2 = np.empty((1, 3)), np.empty((1, 3))
        sensor.sensor_apply(copy.Pp, copy.X, copy.S, table[k:k + 1], att2, rates2)
        assert np.array_equal(att, att2) and np.array_equal(rates, rates2), k
    quiet = Stand({'sensor.noise': False}, seed=11)
    assert not np.any(sensor.noise_table(quiet.Pp, quiet.rng, 10))
