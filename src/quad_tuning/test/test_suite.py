"""The training and validation suites: what they hold, what their members change, the summary."""
import json

import numpy as np
import pytest
from quad_plant_sim import model, sensor
from quad_plant_sim.params import PLANT_INDEX
from quad_plant_sim.stand import Stand

from quad_tuning import suite as suites
from quad_tuning import tune
from quad_tuning.batch_eval import BatchEvaluator, default_plant_params, reference_episode
from quad_tuning.design import load_space


def _signs(member):
    r = member.scenario.setpoints(member.scenario.sample_times())
    return {(j, int(np.sign(v))) for j in range(3) for v in np.unique(r[:, j]) if v != 0}


def test_train_suite_holds_what_the_protocol_promises():
    s = suites.load_suite('train')
    base = default_plant_params()
    # steps of both signs on each axis, yaw included
    assert {(j, sg) for j in range(3) for sg in (-1, 1)} <= set().union(
        *(_signs(m) for m in s.members))
    # a tracking manoeuvre: a setpoint that changes every sample for seconds
    assert any(np.count_nonzero(np.diff(m.scenario.setpoints(m.scenario.sample_times())[:, 0]))
               > 200 for m in s.members)
    # a hold under a constant torque from the start
    assert any(m.scenario.plant.get('disturbance.step_time_s') == 0.0
               and m.scenario.plant.get('disturbance.step_torque_roll', 0) != 0
               for m in s.members)
    pp = [suites.perturbed(base, m.plant) for m in s.members]
    rel = lambda k: sorted({round(p.get(k, base[k]) / base[k], 6) for p in pp})  # noqa: E731
    assert rel('model.ixx') == rel('model.izz') == [0.7, 1.0, 1.3]
    assert rel('model.motor_torque_constant') == rel('model.motor_back_emf_constant') == [
        0.85, 1.0, 1.15]
    assert sorted({p.get('battery.voltage', base['battery.voltage']) for p in pp}) == [14.8, 16.8]
    extra = [p.get('sensor.delay_samples', 1) - 1 for p in pp]
    assert sorted(set(extra)) == [0, 1, 2]
    # the delay margin: 2 extra samples on the stand itself, nothing else perturbed
    margin = [m for m, e in zip(s.members, extra) if e == 2]
    assert margin and all(set(m.plant) == {'extra_delay_samples'} for m in margin)


def test_validation_suite_is_disjoint_from_training():
    train, val = suites.load_suite('train'), suites.load_suite('validation')
    assert not {m.scenario.name for m in train.members} & {m.scenario.name for m in val.members}
    base = default_plant_params()
    inertia = {round(suites.perturbed(base, m.plant)['model.ixx'] / base['model.ixx'], 6)
               for m in val.members if m.plant}
    assert {0.6, 1.4} <= inertia
    assert any(suites.perturbed(base, m.plant).get('sensor.delay_samples') == 3
               for m in val.members)
    assert any(m.scenario.plant.get('disturbance.gust_torque_roll', 0) != 0 for m in val.members)


def test_suite_digest_follows_the_scenario_files(tmp_path):
    (tmp_path / 'a.yaml').write_text('duration_s: 2.0\nrate_hz: 50\n')
    text = 'members:\n  - {scenario: %s, plant: p}\nplants:\n  p: {inertia_scale: 1.1}\n'
    (tmp_path / 's.yaml').write_text(text % (tmp_path / 'a.yaml'))
    one = suites.load_suite(tmp_path / 's.yaml').digest
    (tmp_path / 'a.yaml').write_text('duration_s: 3.0\nrate_hz: 50\n')
    assert suites.load_suite(tmp_path / 's.yaml').digest != one
    (tmp_path / 'bad.yaml').write_text(text.replace('plant: p', 'plant: q') % 'pulse')
    with pytest.raises(suites.SuiteError, match="plant 'q' is not in plants"):
        suites.load_suite(tmp_path / 'bad.yaml')


def test_a_member_may_say_until_when_its_stop_is_by_design(tmp_path):
    text = 'members:\n  - {scenario: pulse, plant: p%s}\nplants:\n  p: {}\n'
    (tmp_path / 's.yaml').write_text(text % ', stop_until_s: 11')
    assert suites.load_suite(tmp_path / 's.yaml').members[0].stop_until_s == 11.0
    (tmp_path / 's.yaml').write_text(text % '')
    assert suites.load_suite(tmp_path / 's.yaml').members[0].stop_until_s == 0.0
    for bad in (', stop_until_s: -1', ', stop_until_s: soon', ', stop_after_s: 3'):
        (tmp_path / 's.yaml').write_text(text % bad)
        with pytest.raises(suites.SuiteError, match='stop_until_s'):
            suites.load_suite(tmp_path / 's.yaml')


def test_a_windup_limit_needs_a_release_time(tmp_path):
    text = 'members:\n  - {scenario: pulse, plant: p%s}\nplants:\n  p: {}\n'
    (tmp_path / 's.yaml').write_text(text % ', stop_until_s: 11, windup_excess_deg: 2.5')
    assert suites.load_suite(tmp_path / 's.yaml').members[0].windup_excess_deg == 2.5
    (tmp_path / 's.yaml').write_text(text % '')
    assert suites.load_suite(tmp_path / 's.yaml').members[0].windup_excess_deg is None
    for bad in (', windup_excess_deg: 2.5', ', stop_until_s: 11, windup_excess_deg: -1',
                ', stop_until_s: 11, windup_excess_deg: much'):
        (tmp_path / 's.yaml').write_text(text % bad)
        with pytest.raises(suites.SuiteError, match='windup_excess_deg'):
            suites.load_suite(tmp_path / 's.yaml')


@pytest.mark.parametrize('plant, columns', [
    ({'inertia_scale': 1.3}, ('model.ixx', 'model.iyy', 'model.izz')),
    ({'motor_constant_scale': 0.85}, ('model.motor_torque_constant',
                                      'model.motor_back_emf_constant')),
    ({'battery_v': 14.8}, ('battery.voltage',)),
    ({'extra_delay_samples': 1}, ('sensor.delay_samples',))])
def test_each_ensemble_key_changes_the_plant_and_the_flight(plant, columns):
    base = default_plant_params()
    member = suites.perturbed(base, plant)
    p0, p1 = model.pack_plant(base)[0], model.pack_plant(member)[0]
    changed = {n for n, c in PLANT_INDEX.items() if p0[c] != p1[c]}
    assert changed == set(columns)
    space = load_space('pid')
    x = space.from_params({f'{a}.pid_{k}': v for a in ('roll', 'pitch', 'yaw')
                           for k, v in (('kp', 1.0), ('ki', 0.2), ('kd', 0.12))})
    nominal = BatchEvaluator(space, 'steps', plant_params=base)(x[None, :])[0]
    other = BatchEvaluator(space, 'steps', plant_params=member)(x[None, :])[0]
    assert other != nominal and np.isfinite(other)


def test_delay_line_publishes_the_sample_d_steps_back():
    for d in range(sensor.MAX_DELAY + 1):
        st = Stand({'sensor.noise': False, 'sensor.delay_samples': d, 'initial.roll': 0.1})
        truth, seen = [], []
        for k in range(8):
            truth.append(st.true_attitude()[0, 0])
            seen.append(st.measure()[0][0, 0])
            st.advance(np.array([1500.0, 1400.0, 1500.0, 1600.0]))
        assert seen[d:] == truth[:len(truth) - d], d


def test_batch_and_node_paths_fly_the_same_late_light_stand():
    base = default_plant_params()
    member = suites.perturbed(base, {'inertia_scale': 0.6, 'extra_delay_samples': 2,
                                     'motor_constant_scale': 1.1, 'battery_v': 15.2})
    params = {'variant': 'pid', 'roll.pid_kp': 0.6, 'pitch.pid_kp': 0.6, 'yaw.pid_kp': 0.3,
              'roll.pid_kd': 0.05, 'pitch.pid_kd': 0.05, 'yaw.pid_kd': 0.04}
    space = load_space('pid')
    full = dict(space.to_params(space.lower), **params)
    ref = reference_episode('pid', full, 'yaw_step', member)['J']
    got = BatchEvaluator(space, 'yaw_step', plant_params=member)(
        space.from_params(full)[None, :])[0]
    assert np.isclose(got, ref, rtol=1e-9, atol=0.0)


def test_sine_excitation_is_a_setpoint_per_sample():
    from quad_scenarios.scenario import load_scenario
    sc = load_scenario('track')
    t = sc.sample_times()
    r = np.degrees(sc.setpoints(t))
    inside = (t >= 1.0) & (t < 9.0)
    np.testing.assert_allclose(r[inside, 0], 10.0 * np.sin(2 * np.pi * (t[inside] - 1.0) / 4.0),
                               atol=1e-9)
    assert np.all(r[t >= 10.0] == 0.0)


def test_robust_protocol_trains_on_the_suite_and_names_it(tmp_path):
    total = tune.run(['pid'], agents=3, iterations=1, runs=1, seed=3, out_dir=tmp_path,
                     command='test', sink=lambda text: None, protocol='robust',
                     train_seeds=1, refine_iterations=0, accept=False, validation_seeds=0)
    s = json.loads((tmp_path / 'pid.summary.json').read_text())
    train = suites.load_suite('train')
    assert s['suite'] == train.describe() == total['suite']
    assert s['scenario'] == f'suite train ({train.digest[:12]})'
    assert 'suite train' in (tmp_path / 'pid.yaml').read_text().splitlines()[0]
    # the cost is the sum over the members (one seed here): the chosen run's best
    space = load_space('pid')
    x = np.array(s['chosen']['vector'])[None, :]
    parts = [BatchEvaluator(space, m.scenario, plant_params=m.plant_params(
        default_plant_params()), seeds=[1])(x)[0] for m in train.members]
    assert np.isclose(s['chosen']['train_cost'], sum(parts), rtol=1e-12)
    with pytest.raises(ValueError, match='not both'):
        tune.run(['pid'], 3, 1, 1, scenario='pulse', suite='train', out_dir=tmp_path)


# The paper's protocol on main before the suites (commit e4840a3): pid and it2_fopid, 2 runs x
# 4 agents x 2 iterations, seed 3, the best cost of each run. A change of the law or plant
# kernels that moves these numbers must say so (and update them).
# From `python -m quad_tuning.tune --variant pid,it2_fopid --agents 4 --iterations 2 --runs 2
# --seed 3 --protocol paper --scenario pulse` at a08501b (anti-windup against the actuator
# limits: these random-start candidates saturate, so their costs moved from the values of
# e4840a3: pid run 1 44.8399 -> 44.5461, it2_fopid 396.30 / 761.18 -> 345.68 / 874.47), and
# again at 30e6da8 (the integration bands of I^lambda and of the PID's integral: pid
# 54.155 / 44.546 -> 47.692 / 89.741, it2_fopid 345.68 / 874.47 -> 343.06 / 2726.23), and in
# session 11 (the PID's band 0.25 -> 0.10 rad: pid 47.692 / 89.741 -> 42.184 / 64.611; the
# bands' 8 s hold limit left it2_fopid's runs bit for bit).
PAPER_GOLDEN = {'pid': [42.18377496271635, 64.61091767711108],
                'it2_fopid': [343.05683587174127, 2726.2327171003103]}


def test_paper_protocol_is_unchanged_and_bit_reproducible(tmp_path):
    argv = ['--variant', 'pid,it2_fopid', '--agents', '4', '--iterations', '2', '--runs', '2',
            '--seed', '3', '--protocol', 'paper', '--scenario', 'pulse']
    assert tune.main(argv + ['--out', str(tmp_path / 'a')]) == 0
    tune.run(['pid', 'it2_fopid'], agents=4, iterations=2, runs=2, seed=3,
             out_dir=tmp_path / 'b', command='test', sink=lambda text: None, protocol='paper')
    for v, golden in PAPER_GOLDEN.items():
        for run in ('a', 'b'):
            s = json.loads((tmp_path / run / f'{v}.summary.json').read_text())
            assert [r['best_cost'] for r in s['runs']] == golden, (v, run)
            assert s['scenario'] == 'pulse' and s['suite'] is None
            assert s['validation_suite'] is None and s['long_run_acceptance'] is False
            assert s['train_seeds'] is None and s['rejected'] == []
