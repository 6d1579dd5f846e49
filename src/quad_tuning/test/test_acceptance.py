"""Acceptance on the validation suite: the limit-cycle detector, settling, rejection reasons."""
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import yaml

from quad_tuning import acceptance, longrun, tune
from quad_tuning.design import load_space
from quad_tuning.outputs import load_parameter_file
from quad_tuning.suite import load_suite

# The PID committed in config/tuned before the training suite (tuned on `pulse` alone, Ki = 0):
# on `yaw_step` it limit-cycles +-55 deg in yaw (issue 22).
PULSE_PID = {'variant': 'pid', 'roll.pid_kp': 1.191302794106481,
             'pitch.pid_kp': 1.1983756105745538, 'yaw.pid_kp': 0.5009308498897854,
             'roll.pid_ki': 0.0, 'pitch.pid_ki': 0.0, 'yaw.pid_ki': 0.0,
             'roll.pid_kd': 0.14744778358499724, 'pitch.pid_kd': 0.1480658751798831,
             'yaw.pid_kd': 0.01171875}
# The same with yaw damped: settles on yaw_step.
DAMPED_PID = dict(PULSE_PID, **{'yaw.pid_kd': 0.08})
SUITE_IT2_FOPID = yaml.safe_load(
    (Path(__file__).parent / 'data' / 'suite_e7101ed_it2_fopid.yaml').read_text()
)['attitude_controller']['ros__parameters']


def test_detector_flags_a_sustained_oscillation_only():
    dt = 0.02
    t = np.arange(250) * dt
    lc = acceptance.limit_cycle(1.0 * np.sin(2 * np.pi * t / 0.5), dt)
    assert lc is not None and abs(lc['amplitude_deg'] - 1.0) < 0.05
    assert abs(lc['period_s'] - 0.5) < 0.05
    decaying = 3.0 * np.exp(-t / 0.3) * np.sin(2 * np.pi * t / 0.5)
    assert acceptance.limit_cycle(decaying, dt) is None
    noise = 0.1 * np.random.default_rng(0).standard_normal(t.size)
    assert acceptance.limit_cycle(noise + 0.3, dt) is None
    assert acceptance.limit_cycle(0.4 * np.sin(2 * np.pi * t / 0.5), dt) is None


def test_detector_flags_the_pulse_tuned_pid_on_yaw_step_and_passes_a_settled_flight():
    bad = acceptance.episode_checks(longrun.fly('pid', PULSE_PID, 'yaw_step'))
    assert not bad['ok']
    assert any(r.startswith('yaw limit cycle') for r in bad['reasons']), bad['reasons']
    good = acceptance.episode_checks(longrun.fly('pid', DAMPED_PID, 'yaw_step'))
    assert good['ok'], good['reasons']


def test_touching_a_stop_and_not_settling_are_reasons():
    run = longrun.fly('pid', DAMPED_PID, 'yaw_step')
    run['y_true'] = run['y_true'].copy()
    run['y_true'][100, 0] = np.radians(34.8)
    run['y_true'][-20:, 1] = np.radians(3.0)
    reasons = acceptance.episode_checks(run)['reasons']
    assert any('touches a stop' in r for r in reasons)
    assert any(r.startswith('pitch does not settle') for r in reasons)
    run['y_true'][50, 2] = np.nan
    assert acceptance.episode_checks(run)['reasons'] == ['non-finite flight']


def test_a_stop_before_stop_until_s_is_by_design_and_after_it_a_reason():
    """saturating_gust pins the stand until ~10 s: only a stop after stop_until_s counts."""
    run = longrun.fly('pid', DAMPED_PID, 'yaw_step')
    run['y_true'] = run['y_true'].copy()
    k = int(round(4.0 / run['dt']))
    run['y_true'][k, 0] = np.radians(35.0)
    assert any('touches a stop' in r for r in acceptance.episode_checks(run)['reasons'])
    assert acceptance.episode_checks(run, stop_until_s=5.0)['ok']
    run['y_true'][2 * k, 1] = np.radians(-35.0)
    reasons = acceptance.episode_checks(run, stop_until_s=5.0)['reasons']
    assert reasons == ['touches a stop after t = 5 s (|roll/pitch| up to 35.0 deg)']


def test_the_validation_gust_rejects_a_set_that_slams_onto_the_opposite_stop():
    """
    saturating_gust@nominal: the gust pins every set on +35 deg; a wound-up return is refused.

    The suite-tuned it2_fopid of study e7101ed (roll lambda 1.08, data/): on the law before the
    integration band (5907b1f) it slammed onto -35 deg at t = 10.4 s, which the stop check after
    stop_until_s refuses (the test above); with the band it returns within a few degrees.
    """
    one = load_suite('validation')
    member = [m for m in one.members if m.label == 'saturating_gust@nominal']
    assert member and member[0].stop_until_s == 11.0
    val = type(one)(one.name, one.path, one.digest, one.description, member)
    out = acceptance.validate('it2_fopid', SUITE_IT2_FOPID, suite=val)
    assert out['ok'], out['reasons']
    assert out['members']['saturating_gust@nominal']['peak_roll_pitch_deg'] < 10.0


def gust_member(limit_deg=2.5):
    """Return the validation suite's saturating_gust@nominal alone, with a windup limit."""
    one = load_suite('validation')
    member = [replace(m, windup_excess_deg=limit_deg) for m in one.members
              if m.label == 'saturating_gust@nominal']
    assert member and member[0].stop_until_s == 11.0
    return type(one)(one.name, one.path, one.digest, one.description, member), member[0]


def test_the_validation_gust_refuses_an_integral_that_winds_up_on_the_release():
    """
    saturating_gust@nominal's windup check: the return may undershoot 2.5 deg beyond no-integral.

    The suite PID committed at 0fbedbb (roll Ki 1.20; data/) integrates inside its band on the
    way into the stop and back out: off the stops and settled, so the stop and settling checks
    pass it; the windup check refuses it (+10.9 deg on the 0.25 rad band it was tuned with,
    +3.1 deg on today's 0.10 rad band). With its roll Ki cut to 0.15 it passes, and the
    suite-tuned it2_fopid of e7101ed passes. config/suites/validation.yaml sets this limit
    (since session 11), so such a PID is never written.
    """
    val, member = gust_member()
    pid = load_parameter_file(Path(__file__).parent / 'data' / 'suite_0fbedbb_pid.yaml')
    out = acceptance.validate('pid', pid, suite=val)
    w = out['members']['saturating_gust@nominal']['windup']
    assert not out['ok'] and w['excess_deg'] > 2.5, w
    assert any('winds up: the return from the stop undershoots' in r for r in out['reasons'])
    assert not any('touches a stop' in r or 'settle' in r for r in out['reasons'])
    tamed = dict(pid, **{'roll.pid_ki': 0.15})
    out = acceptance.validate('pid', tamed, suite=val)
    assert out['ok'], out['reasons']
    assert out['members']['saturating_gust@nominal']['windup']['excess_deg'] <= 2.5
    out = acceptance.validate('it2_fopid', SUITE_IT2_FOPID, suite=val)
    assert out['ok'] and out['members']['saturating_gust@nominal']['windup']['excess_deg'] < 2.5


def test_return_undershoot_counts_only_a_pinned_axis_past_its_final_level():
    dt = 0.02
    t = np.arange(0.0, 20.0, dt)
    roll = np.where(t < 10.0, 35.0, 35.0 * np.exp(-(t - 10.0)) - 4.0 * np.exp(-(t - 15.0) ** 2))
    run = {'dt': dt, 'y_true': np.radians(np.c_[roll, 0.5 * np.sin(t), 0 * t])}
    got = acceptance.return_undershoot(run, 10.0)
    assert 3.5 < got < 4.1, got          # roll only: pitch never sat beyond 30 deg
    assert acceptance.return_undershoot(run, 5.0) == got
    run['y_true'][:, 0] *= -1.0           # pinned on the other stop: the other side counts
    assert abs(acceptance.return_undershoot(run, 10.0) - got) < 1e-9
    assert acceptance.return_undershoot({'dt': dt, 'y_true': 0 * run['y_true']}, 10.0) == 0.0
    assert acceptance.without_integral({'roll.k21': 1.0, 'roll.pid_ki': 2.0, 'roll.k1': 3.0}) \
        == {'roll.k21': 0.0, 'roll.pid_ki': 0.0, 'roll.k1': 3.0}


def test_acceptance_rejects_a_known_bad_candidate_with_its_reason():
    """_choose tries the candidates in rank order; the limit-cycling PID is rejected, why."""
    space = load_space('pid')
    bad, good = space.from_params(PULSE_PID), space.from_params(DAMPED_PID)
    result = SimpleNamespace(best_cost=np.array([1.0, 2.0]), best_x=np.array([bad, good]))
    said = []
    one = load_suite('validation')
    val = type(one)(one.name, one.path, one.digest, one.description,
                    [m for m in one.members if m.label == 'yaw_step@nominal'])
    params, chosen, rejected = tune._choose(space, result, None, [], True, None,
                                            validation_suite=val, sink=said.append)
    assert [r['source'] for r in rejected] == ['run 0']
    assert any('yaw_step@nominal: yaw limit cycle' in r for r in rejected[0]['reasons'])
    assert said and 'rejected run 0' in said[0] and 'yaw limit cycle' in said[0]
    assert chosen['source'] == 'run 1' and params['yaw.pid_kd'] == 0.08
    assert chosen['validation']['ok'] and 'long_run' in chosen


def test_adaptation_that_costs_more_than_it_gives_is_refused():
    """A wild gamma (the adaptation fights the fixed gains) against the same set with gamma 0."""
    from quad_attitude_control.paths import config_dir
    from quad_tuning.outputs import load_parameter_file
    params = load_parameter_file(config_dir() / 'tuned' / 'adaptive_it2_fopid.yaml')
    wild = dict(params, **{f'{a}.gamma_{k}': 50.0 for a in ('roll', 'pitch') for k in 'pd'})
    on = longrun.acceptance('adaptive_it2_fopid', wild, seed=tune.ACCEPT_SEED)
    got = acceptance.adaptation_check('adaptive_it2_fopid', wild, on, seed=tune.ACCEPT_SEED)
    assert acceptance.adaptation_off(wild)['roll.gamma_p'] == 0.0
    assert got['iae_set_deg_s'] > got['iae_gamma0_deg_s']
    assert not got['ok'] and got['mean_diff_deg_s'] > got['ci95_half']


def test_a_study_whose_candidates_all_fail_writes_nothing_and_says_why(tmp_path):
    said = []
    tune.run(['pid'], agents=3, iterations=1, runs=1, seed=3, out_dir=tmp_path, command='test',
             sink=said.append, protocol='robust', train_seeds=1, refine_iterations=0,
             validation_seeds=0, bounds=None)
    import json
    s = json.loads((tmp_path / 'pid.summary.json').read_text())
    assert s['validation_suite']['name'] == 'validation' and s['chosen'] is None
    assert not (tmp_path / 'pid.yaml').exists()
    assert s['rejected'] and all(r['reasons'] for r in s['rejected'])
    assert any(t.startswith('pid: rejected run 0') for t in said)
    assert any('no tuned set passed the acceptance' in t for t in said)
    assert s['heldout_best_rejected']['source'] == s['rejected'][0]['source']
