"""
Identification (issue 18): excitation scenario, bag reading, fit on stands of known truth, CLI.

Stands are drawn from seeds the identification does not see (flight.random_stand), flown with
the PID preset on config/scenarios/identify.yaml and written as MCAP rosbag2 with the project's
bag writer; the identification reads only the bag.
"""
import numpy as np
import pytest
import yaml

from quad_identification import cli, fit
from quad_identification.flight import fly_to_bag, random_stand
from quad_identification.params_file import load_plant_params
from quad_identification.recording import find_hold, read_recording
from quad_identification.validation import validate
from quad_scenarios.scenario import load_scenario, scenario_path, ScenarioError


def test_identify_scenario_excites_each_axis_in_turn_then_holds():
    sc = load_scenario('identify')
    assert sc.duration_s == 60.0 and len(sc.setpoint_changes()) <= 100
    r = np.degrees(sc.setpoints(sc.sample_times()))
    assert np.abs(r).max() <= 20.0 + 1e-9
    t = sc.sample_times()
    for j, (a, b) in enumerate(((2, 18), (18, 34), (34, 50))):
        inside = (t >= a) & (t < b)
        assert len(np.unique(r[inside, j])) >= 3            # multi-level, several steps
        assert np.all(r[~inside, j] == 0.0)                 # one axis at a time
    assert np.all(r[t >= 50] == 0.0)                        # the hold


def test_excitation_is_seeded_and_keeps_the_axis_profile_around_it(tmp_path):
    path = tmp_path / 's.yaml'
    doc = {'duration_s': 10, 'setpoints_deg': {'roll': [[0, 5], [8, -5]]},
           'excitation': [{'axis': 'roll', 'kind': 'prbs', 'start_s': 2, 'duration_s': 4,
                           'amplitude_deg': 10, 'bit_s': 0.5, 'levels': 2, 'seed': 3}]}
    path.write_text(yaml.safe_dump(doc))
    a, b = load_scenario(str(path)), load_scenario(str(path))
    t = np.arange(0, 10, 0.02)
    ra = np.degrees(a.setpoints(t))[:, 0]
    np.testing.assert_array_equal(ra, np.degrees(b.setpoints(t))[:, 0])
    assert np.all(ra[t < 2] == 5) and np.all(ra[(t >= 6) & (t < 8)] == 5)
    assert np.all(ra[t >= 8] == -5)
    assert set(np.round(ra[(t >= 2) & (t < 6)], 9)) <= {-10.0, 10.0}
    doc['excitation'][0]['kind'] = 'chirp'
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ScenarioError, match='kind: prbs'):
        load_scenario(str(path))


def test_bag_reads_back_what_was_flown(tmp_path):
    run = fly_to_bag(tmp_path / 'bag', 'identify', random_stand(5), 'pid')
    rec = read_recording(tmp_path / 'bag')
    assert rec.n == 3000 and rec.rate_hz == pytest.approx(50.0) and rec.segments == [(0, 3000)]
    np.testing.assert_allclose(rec.att, run['y'], atol=1e-12)
    np.testing.assert_allclose(rec.rates, run['rates'], atol=1e-12)
    np.testing.assert_array_equal(rec.esc, run['esc'])
    first, end = find_hold(rec)
    assert 50.0 < rec.t[first] < 52.0 and end == 3000


@pytest.fixture(scope='module')
def validated(tmp_path_factory):
    folder = tmp_path_factory.mktemp('identify')
    return {seed: validate(seed, folder) for seed in (2, 3)}


@pytest.mark.parametrize('seed', (2, 3))
def test_identified_twin_matches_the_hidden_stand(validated, seed):
    r = validated[seed]
    e = r['errors']
    for name in fit.INERTIAS + ('model.motor_torque_constant',):
        assert abs(e[name]) <= 0.05, (name, e[name])
    for name in fit.VISCOUS + fit.COULOMB:
        assert abs(e[name]) <= 0.25, (name, e[name])
    assert abs(e['stand.cg_height']) <= 0.001
    assert e['sensor.delay_samples'] == 0
    for name in ('sensor.attitude_noise_std', 'sensor.rate_noise_std'):
        assert abs(e[name]) <= 0.15, (name, e[name])
    assert r['replay_pulse_rms_deg'] <= 0.5 and r['replay_rms_deg'] <= 0.5
    assert r['identify_seconds'] <= 60.0


def test_confidence_intervals_are_not_overconfident(validated):
    # The CIs are what a user sees. Measured over seeds 1-10 they cover the truth for ~90 % of
    # the values (benchmarks/bench_identify.py); no error may exceed twice its 95 % CI.
    for seed, r in validated.items():
        ci = r['report']['parameters']
        for name in fit.FREE:
            err = abs(r['twin'][name] - r['truth'][name])
            assert err <= 2.0 * ci[name]['ci95'], (seed, name, err, ci[name]['ci95'])


def test_written_file_loads_in_plant_sim_tuner_and_evaluator(validated):
    from quad_plant_sim.params import resolve
    from quad_tuning.batch_eval import Episodes
    twin = validated[2]['twin']
    resolve(twin)
    ep = Episodes('pulse', twin)
    assert ep.stand.Pp[0, 0] == pytest.approx(twin['model.ixx'])


def test_unexcited_axis_is_a_clear_error(tmp_path, capsys):
    path = tmp_path / 'noyaw.yaml'
    sc = yaml.safe_load(scenario_path('identify').read_text())
    sc['excitation'] = [x for x in sc['excitation'] if x['axis'] != 'yaw']
    path.write_text(yaml.safe_dump(sc))
    fly_to_bag(tmp_path / 'bag', str(path), random_stand(4), 'pid')
    out = tmp_path / 'p.yaml'
    assert cli.main([str(tmp_path / 'bag'), '--out', str(out), '--quiet']) == 2
    err = capsys.readouterr().err
    assert 'yaw was never excited' in err and '--fix model.izz' in err and not out.exists()


def test_cli_writes_file_and_report(tmp_path, capsys):
    fly_to_bag(tmp_path / 'bag', 'identify', random_stand(6), 'pid')
    out = tmp_path / 'plant_sim.mine.yaml'
    assert cli.main([str(tmp_path / 'bag'), '--out', str(out), '--quiet', '--delay', '1',
                     '--fix', 'stand.cg_height']) == 0
    assert 'wrote' in capsys.readouterr().out
    values = load_plant_params(out)
    assert values['sensor.delay_samples'] == 1
    assert values['stand.cg_height'] == 0.0          # fixed: the base value
    for suffix in ('.report.json', '.report.md', '.fit.png'):
        assert (tmp_path / f'plant_sim.mine{suffix}').stat().st_size > 200
    assert 'model.ixx' in (tmp_path / 'plant_sim.mine.report.md').read_text()


@pytest.mark.parametrize('argv, match', [
    (['nowhere', '--out', 'x.yaml'], 'does not exist'),
    (['BAG', '--out', 'x.yaml', '--fix', 'model.mass'], 'not fitted'),
    (['BAG', '--out', 'x.yaml', '--command-lag-ms', '-1'], 'ms >= 0 or auto'),
    (['BAG', '--out', 'x.yaml', '--command-lag-ms', 'soon'], 'ms >= 0 or auto'),
    (['BAG', '--out', 'x.yaml', '--command-lag-ms', 'nan'], 'ms >= 0 or auto'),
])
def test_cli_bad_input_one_sentence(tmp_path, capsys, argv, match):
    argv = [str(tmp_path / 'bag') if a == 'BAG' else a for a in argv]
    assert cli.main(argv) == 2
    assert match in capsys.readouterr().err


def _copy_bag(src, dst, keep):
    """Rewrite a bag keeping the records for which keep(topic, index) is true."""
    from rosbags.rosbag2 import Reader
    from quad_logging.bag import BagBuffer
    buf = BagBuffer()
    seen = {}
    with Reader(src) as reader:
        for conn, t, data in reader.messages():
            i = seen[conn.topic] = seen.get(conn.topic, -1) + 1
            if keep(conn.topic, i):
                buf.records.append((conn.topic, conn.msgtype, t, bytes(data)))
    buf.write(dst)


def test_missing_samples_split_the_recording_and_missing_commands_are_held(tmp_path):
    run = fly_to_bag(tmp_path / 'full', 'identify', random_stand(5), 'pid')
    _copy_bag(tmp_path / 'full', tmp_path / 'holes',
              lambda topic, i: not (topic == '/attitude' and 1000 <= i < 1005)
              and not (topic == '/esc_command' and i in (200, 201)))
    rec = read_recording(tmp_path / 'holes')
    assert rec.n == 3000 and rec.segments == [(0, 1000), (1005, 3000)]
    assert rec.filled_esc >= 2
    np.testing.assert_array_equal(rec.esc[200], run['esc'][199])    # held, as the ESCs do
    np.testing.assert_array_equal(rec.esc[202], run['esc'][202])
    assert np.all(np.isnan(rec.att[1000:1005]))
    w = fit.cut_windows(rec, 50, 1, 50)
    for a in w.starts:                                    # no window spans the gap
        assert a + 51 <= 1000 or a >= 1005
    # yaw moves after the gap (34-50 s): np.unwrap had made all of it NaN, "never excited"
    from quad_identification.pipeline import axis_ranges_deg, diff_noise
    moved, commanded = axis_ranges_deg(rec, rec.n)
    assert moved[2] > 10.0 and commanded[2] > 10.0
    assert np.all(np.isfinite(diff_noise(rec, *find_hold(rec))))
    _copy_bag(tmp_path / 'full', tmp_path / 'noesc', lambda topic, i: topic != '/esc_command')
    with pytest.raises(ValueError, match='no /esc_command'):
        read_recording(tmp_path / 'noesc')


def test_noise_free_recording_gives_the_stand_exactly(tmp_path):
    # The fit flies the same plant kernel as the stand: without noise its optimum is the truth.
    from quad_identification.pipeline import identify
    from quad_plant_sim.params import resolve
    truth = dict(random_stand(9), **{'sensor.noise': False})
    sc = load_scenario('identify')
    sc.plant['sensor.noise'] = False
    fly_to_bag(tmp_path / 'bag', sc, truth, 'pid')
    ident = identify(read_recording(tmp_path / 'bag'), resolve({}))
    t = resolve(truth)
    assert ident.delay == 1
    for name, value in ident.values.items():
        assert abs(value - t[name]) <= 1e-6 * max(abs(t[name]), 1e-3), (name, value, t[name])


def test_a_bag_without_setpoints_is_refused(tmp_path, capsys):
    # Issue 26: a recorder that missed the setpoint burst gave a wrong twin with exit 0.
    fly_to_bag(tmp_path / 'full', 'identify', random_stand(6), 'pid')
    _copy_bag(tmp_path / 'full', tmp_path / 'nosp', lambda topic, i: topic != '/attitude_setpoint')
    out = tmp_path / 'p.yaml'
    assert cli.main([str(tmp_path / 'nosp'), '--out', str(out), '--quiet']) == 2
    err = capsys.readouterr().err
    assert 'has no /attitude_setpoint messages' in err and not out.exists()


def test_missing_commands_are_counted_in_the_refusal(tmp_path):
    # Issue 26: "most samples have no command" was printed when 9 % lacked one.
    fly_to_bag(tmp_path / 'full', 'identify', random_stand(5), 'pid')
    _copy_bag(tmp_path / 'full', tmp_path / 'some',
              lambda topic, i: not (topic == '/esc_command' and i % 11 == 0))
    with pytest.raises(ValueError, match=r'273 of 3000 /attitude samples \(9\.1%'):
        read_recording(tmp_path / 'some')


def test_a_twin_that_does_not_explain_the_flight_is_refused(tmp_path, capsys):
    # Issue 26: a realtime flight's fit left residuals 6.9x (then 16.6x) the hold's noise, the
    # truth outside nearly every CI, and was written with exit 0. Here 2.2 s of the yaw
    # excitation lose their commands (held over, as the ESCs would): the stand flew commands
    # the fit does not know, so no twin can explain the flight down to the noise.
    fly_to_bag(tmp_path / 'full', 'identify', None, 'pid')
    _copy_bag(tmp_path / 'full', tmp_path / 'held',
              lambda topic, i: not (topic in ('/esc_command', '/controller/state')
                                    and 2000 <= i < 2110))
    out = tmp_path / 'p.yaml'
    assert cli.main([str(tmp_path / 'held'), '--out', str(out), '--quiet']) == 2
    err = capsys.readouterr().err
    assert 'does not explain' in err and 'x the sensor noise on the hold' in err, err
    assert not out.exists()


def test_cli_refuses_a_command_lag_of_a_whole_period(tmp_path, capsys):
    fly_to_bag(tmp_path / 'bag', 'identify', None, 'pid')
    assert cli.main([str(tmp_path / 'bag'), '--out', str(tmp_path / 'p.yaml'), '--quiet',
                     '--command-lag-ms', '20']) == 2
    assert 'must be below 20 ms (one sample period at 50 Hz)' in capsys.readouterr().err


def test_a_command_lag_flown_and_fitted_gives_the_stand_exactly(tmp_path):
    # The fit's kernels hold the previous command for the lag's sub-steps as the stand does:
    # noise-free, the optimum at the flown lag is the truth.
    from quad_identification.pipeline import identify
    from quad_plant_sim.params import resolve
    truth = dict(random_stand(9), **{'sensor.noise': False})
    sc = load_scenario('identify')
    sc.plant['sensor.noise'] = False
    fly_to_bag(tmp_path / 'bag', sc, truth, 'pid', lags=7)
    ident = identify(read_recording(tmp_path / 'bag'), resolve({}), lags=(7,))
    t = resolve(truth)
    assert ident.delay == 1 and ident.lag == 7
    for name, value in ident.values.items():
        assert abs(value - t[name]) <= 1e-6 * max(abs(t[name]), 1e-3), (name, value, t[name])


def test_a_constant_command_lag_is_found_and_the_stand_lands_within_its_cis(tmp_path, capsys):
    # A stand whose commands all reach the motors 5 ms after their sample (a real-time link
    # with a steady latency). Fitted as if at the sample (the default, lockstep's) the twin
    # does not explain the flight and is refused; `--command-lag-ms auto` finds the 5 ms and
    # lands the parameters within their 95 % CIs (measured 2026-12-21: |z| <= 1.3 for 10 of
    # 11, iyy 2.3).
    import json
    from quad_plant_sim.params import resolve
    truth = random_stand(7)
    fly_to_bag(tmp_path / 'bag', 'identify', truth, 'pid', lags=5)
    out = tmp_path / 'p.yaml'
    assert cli.main([str(tmp_path / 'bag'), '--out', str(out), '--quiet']) == 2
    assert 'does not explain' in capsys.readouterr().err and not out.exists()
    assert cli.main([str(tmp_path / 'bag'), '--out', str(out), '--quiet',
                     '--command-lag-ms', 'auto']) == 0
    report = json.loads(out.with_suffix('.report.json').read_text())
    assert report['command_lag_ms'] == 5.0
    costs = report['normalised_ssr_by_command_lag_substeps']
    assert min(costs, key=costs.get) == '5' and costs['0'] > 1.2 * costs['5']
    t = resolve(truth)
    z = {n: abs(p['value'] - t[n]) / (p['ci95'] / 1.96) for n, p in report['parameters'].items()}
    assert sum(v > 1.96 for v in z.values()) <= 1 and max(z.values()) < 3.0, z
    assert 'reaching the motors 5 ms after their sample' in out.read_text()


def test_commands_taking_effect_at_varying_times_are_refused_with_the_reason(tmp_path, capsys):
    # What a stand flown in real time through serial_bridge does (issue 26): each command
    # reaches the motors at its own time, 2-9 ms after its sample (the virtual board's arrival
    # times, 2026-12-21: median 4 ms). The pivot's stick-slip turns a millisecond into
    # degrees; no one lag explains the flight (the realtime bag: 5.7x the hold's noise at
    # lag 0, 5.8x at the best), so the twin is refused whatever lag is given.
    rng = np.random.default_rng(26)
    counts = np.array([62, 730, 1423, 724, 207, 48, 13, 5])      # 2..9 ms, the board's
    lags = rng.choice(np.arange(2, 10), 3000, p=counts / counts.sum())
    fly_to_bag(tmp_path / 'bag', 'identify', random_stand(7), 'pid', lags=lags)
    out = tmp_path / 'p.yaml'
    for lag in ('4', 'auto'):
        assert cli.main([str(tmp_path / 'bag'), '--out', str(out), '--quiet',
                         '--command-lag-ms', lag]) == 2
        err = capsys.readouterr().err
        assert 'does not explain' in err and 'varying times' in err, err
        assert not out.exists()


def test_commands_in_whole_microseconds_are_fitted_as_the_serial_link_carried_them(tmp_path):
    # serial_bridge sends whole microseconds (protocol.py rounds half to even). A realtime
    # flight fitted with the controller's unrounded commands passed the noise check (1.97x)
    # with the truth up to 23 CIs away; here the batch flight of such a stand: fitted as
    # published (--link graph) it exits 0 with the truth outside several CIs, read as the link
    # carried the commands (auto: the bag holds serial_bridge's /esc_applied) within them
    # (measured 2026-12-21, stand seed 5: |z| <= 1.1 against up to 8.4).
    import json
    from quad_plant_sim.params import resolve
    truth = random_stand(5)
    run = fly_to_bag(tmp_path / 'bag', 'identify', truth, 'pid', link='serial')
    assert np.all(run['applied'] == np.round(run['esc'])) and np.any(run['applied'] != run['esc'])
    assert read_recording(tmp_path / 'bag').link == 'serial'
    t = resolve(truth)
    z = {}
    for link in ('graph', 'auto'):
        out = tmp_path / f'{link}.yaml'
        assert cli.main([str(tmp_path / 'bag'), '--out', str(out), '--quiet', '--link', link]) == 0
        report = json.loads(out.with_suffix('.report.json').read_text())
        assert report['link'] == ('graph' if link == 'graph' else 'serial')
        z[link] = {n: abs(p['value'] - t[n]) / (p['ci95'] / 1.96)
                   for n, p in report['parameters'].items()}
    assert sum(v > 1.96 for v in z['graph'].values()) >= 3, z['graph']
    assert max(z['auto'].values()) < 1.96, z['auto']


def _with_armed_flag(src, dst, armed):
    """Rewrite a serial flight's bag with serial_bridge's /esc_applied: armed(k) at sample k."""
    from rosbags.rosbag2 import Reader
    from quad_attitude_control import interface as itf
    from quad_logging.bag import BagBuffer, TYPESTORE
    buf = BagBuffer()
    k = 1                       # /esc_applied starts at sample 1 (the pulses before it)
    with Reader(src) as reader:
        for conn, t, data in reader.messages():
            if conn.topic == itf.absolute(itf.ESC_APPLIED_TOPIC):
                m = TYPESTORE.deserialize_cdr(data, conn.msgtype)
                m = type(m)(header=m.header, name=list(itf.ESC_APPLIED_NAMES),
                            position=m.position, velocity=m.velocity,
                            effort=np.r_[m.effort, float(armed(k)), np.zeros(7)])
                data = TYPESTORE.serialize_cdr(m, conn.msgtype)
                k += 1
            buf.records.append((conn.topic, conn.msgtype, t, bytes(data)))
    buf.write(dst)


@pytest.fixture(scope='module')
def serial_bag(tmp_path_factory):
    """Return the bag of a serial flight (stand seed 5) of identify.yaml: the hold from 50 s."""
    path = tmp_path_factory.mktemp('serial') / 'bag'
    fly_to_bag(path, 'identify', random_stand(5), 'pid', link='serial')
    return path


@pytest.mark.parametrize('armed, match', [
    # CI, 2026-12-21: a realtime flight disarmed at 48 s (the bridge's telemetry fail-safe);
    # the hold flown with the motors stopped passed the noise check; the truth 2-118 CIs away
    (lambda k: k < 2400, 'disarmed at 48.0 s of 60.0 s, before the hold (from 51.5 s)'),
    (lambda k: k < 2700, 'disarmed at 54.0 s of 60.0 s, 2.5 s into the hold (the fit needs 4'),
    (lambda k: not 1000 <= k < 1010, 'disarmed at 20.0 s and armed again at 20.2 s'),
    (lambda k: False, 'the board was never armed'),
])
def test_a_flight_the_motors_stopped_in_is_refused_with_when(serial_bag, tmp_path, capsys,
                                                             armed, match):
    _with_armed_flag(serial_bag, tmp_path / 'bag', armed)
    out = tmp_path / 'twin.yaml'
    assert cli.main([str(tmp_path / 'bag'), '--out', str(out), '--quiet']) == 2
    err = capsys.readouterr().err
    assert err.startswith('error: ') and err.count('\n') == 1 and match in err, err
    assert not out.exists()


def test_samples_before_arming_and_after_a_disarm_past_the_hold_are_left_out(serial_bag,
                                                                             tmp_path):
    _with_armed_flag(serial_bag, tmp_path / 'bag', lambda k: 100 <= k < 2900)
    full, rec = read_recording(serial_bag), read_recording(tmp_path / 'bag')
    assert full.disarmed_cut == (0, 0) and full.n == 3000
    assert rec.disarmed_cut == (100, 100) and rec.n == 2800 and rec.link == 'serial'
    for name in ('att', 'rates', 'esc', 'setpoint'):
        np.testing.assert_array_equal(getattr(rec, name), getattr(full, name)[100:2900])
    assert rec.t[0] == 0.0 and rec.segments == [(0, 2800)]
    assert find_hold(rec) == (find_hold(full)[0] - 100, 2800)


def test_pulses_the_board_ran_instead_of_the_commands_are_taken_from_it(tmp_path, capsys):
    # The controller's watchdog stop (no /attitude for 100 ms) is stamped zero: it answers no
    # sample, so the bag's /esc_command does not hold it, but the board ran it (/esc_applied
    # shows the stop pulse). Here 100 ms of stop pulses in the pitch excitation: fitted with
    # the bag's commands, refused (2.5x the hold's noise, measured 2026-12-21); with the
    # board's pulses, within the CIs.
    import json
    from quad_plant_sim.params import resolve
    truth = random_stand(5)
    stops = {k: [1000.0] * 4 for k in range(1500, 1505)}
    run = fly_to_bag(tmp_path / 'bag', 'identify', truth, 'pid', link='serial', board=stops)
    rec = read_recording(tmp_path / 'bag')
    assert rec.from_board == 5 and np.all(rec.esc[1500:1505] == 1000.0)
    np.testing.assert_array_equal(rec.esc, run['applied'])
    t = resolve(truth)
    out = tmp_path / 'twin.yaml'
    assert cli.main([str(tmp_path / 'bag'), '--out', str(out)]) == 0
    assert '5 taken from the board' in capsys.readouterr().err
    report = json.loads(out.with_suffix('.report.json').read_text())
    assert report['commands_from_board'] == 5
    z = {n: abs(p['value'] - t[n]) / (p['ci95'] / 1.96) for n, p in report['parameters'].items()}
    assert max(z.values()) < 4.0 and sum(v > 1.96 for v in z.values()) <= 2, z
