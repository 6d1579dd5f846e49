"""
Fly a scenario on simulated stands and record it as an MCAP rosbag2, as the real graph would.

The identification's rehearsal and its validation: `fly_to_bag` flies the stand model (`Stand`)
with a controller (`AttitudeLaw`) sample by sample in the lockstep graph's order (sensor sample
-> control step -> plant advance over one period) and writes /attitude (sensor_msgs/Imu),
/esc_command (sensor_msgs/JointState) and /attitude_setpoint (geometry_msgs/Vector3Stamped) with
the topic contract of quad_attitude_control.interface, through quad_logging.bag's writer.
`random_stand` draws a stand whose parameters the identification does not see (issue 18 §3).
"""
import numpy as np

from quad_attitude_control import interface as itf

from quad_logging.bag import BagBuffer, TYPESTORE

T0_NS = 1_000_000_000          # stamp of the first sample (a zero stamp means "now" on topics)


def random_stand(seed, base=None):
    """
    Return flat plant parameters of a stand drawn from `seed`, and the factors drawn.

    Inertias x U(0.7, 1.3) each, motor torque constant x U(0.8, 1.2), pivot friction (viscous
    and Coulomb, each axis) x log-U(0.5, 2), CG height U(0, 1 cm), sensor noise (attitude and
    rate terms, vibration included) x log-U(0.3, 3) each; everything else is `base`.
    """
    from quad_tuning.batch_eval import default_plant_params
    rng = np.random.default_rng([18, int(seed)])
    params = dict(default_plant_params() if base is None else base)
    from quad_plant_sim.params import resolve
    full = resolve(params)
    out = dict(params)
    for name in ('model.ixx', 'model.iyy', 'model.izz'):
        out[name] = full[name] * rng.uniform(0.7, 1.3)
    motor = 'model.motor_torque_constant'
    out[motor] = full[motor] * rng.uniform(0.8, 1.2)
    for kind in ('viscous', 'coulomb'):
        for axis in itf.AXES:
            name = f'stand.{kind}_friction_{axis}'
            out[name] = full[name] * float(np.exp(rng.uniform(np.log(0.5), np.log(2.0))))
    out['stand.cg_height'] = rng.uniform(0.0, 0.01)
    f_att, f_rate = np.exp(rng.uniform(np.log(0.3), np.log(3.0), 2))
    for name in ('sensor.attitude_noise_std', 'sensor.vibration_attitude'):
        out[name] = full[name] * f_att
    for name in ('sensor.rate_noise_std', 'sensor.vibration_rate'):
        out[name] = full[name] * f_rate
    out['sensor.seed'] = int(seed)
    return out


def fly(scenario, plant_params, controller_params, variant='pid', noise=None, lags=None,
        link='graph', board=None):
    """
    Fly `scenario` once; return {t [K] s, r [K,3], y [K,3], rates [K,3], esc [K,4], true [K,3]}.

    y and rates are what /attitude publishes (the angles pass the message's quaternion), true
    the stand's true attitude at each sample time. `noise` (bool) overrides the scenario's.
    lags: the command lag [sub-steps], one value or one per sample (default 0): the command
    answering sample k reaches the motors that many sub-steps after it, the previous one runs
    until then (a stand flown in real time; quad_identification.kernels). link 'serial': the
    stand gets each command in whole microseconds, as through serial_bridge (then `applied`
    [K,4] holds them), 'graph' as published. board {k: pulses}: what a serial stand ran after
    sample k instead of its command (e.g. the controller's watchdog stop, which the recording
    does not hold), in `applied` too.
    """
    from quad_attitude_control.law import AttitudeLaw
    from quad_plant_sim.stand import Stand
    params = scenario.plant_params(plant_params)
    params['rate_hz'] = scenario.rate_hz
    if noise is not None:
        params['sensor.noise'] = bool(noise)
    stand = Stand(params, n=1)
    row = dict(controller_params, rate_hz=scenario.rate_hz)
    row.pop('variant', None)
    law = AttitudeLaw(variant, row)
    t = scenario.sample_times()
    R = scenario.setpoints(t)
    K = len(t)
    from .fit import sample_lags
    lags = sample_lags(0 if lags is None else lags, K)
    n_sub = stand.substeps_per_step
    if link not in ('graph', 'serial') or (board and link != 'serial'):
        raise ValueError(f"link must be 'graph' or 'serial' (board: serial), got {link!r}.")
    y, rates, esc, applied, true = (np.empty((K, n)) for n in (3, 3, 4, 4, 3))
    for k in range(K):
        true[k] = stand.true_attitude()[0]
        att, w = stand.measure()
        y[k] = itf.quaternion_to_euler(*itf.euler_to_quaternion(*att[0]))
        rates[k] = w[0]
        esc[k] = law.step(R[k], y[k], rates[k])[0]
        applied[k] = np.round(esc[k]) if link == 'serial' else esc[k]
        if board and k in board:
            applied[k] = board[k]
        if lags[k] and k:
            stand.advance(applied[k - 1], n_substeps=int(lags[k]))
        stand.advance(applied[k], n_substeps=n_sub - int(lags[k]) if k else n_sub)
    run = {'t': t, 'r': R, 'y': y, 'rates': rates, 'esc': esc, 'true': true}
    if link == 'serial':
        run['applied'] = applied
    return run


def _stamp(ns):
    Time = TYPESTORE.types['builtin_interfaces/msg/Time']
    Header = TYPESTORE.types['std_msgs/msg/Header']
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=itf.FRAME_ID)


def _imu(ns, att, rates):
    types = TYPESTORE.types
    q = itf.euler_to_quaternion(*att)
    return types[itf.ATTITUDE_TYPE](
        header=_stamp(ns),
        orientation=types['geometry_msgs/msg/Quaternion'](x=q[0], y=q[1], z=q[2], w=q[3]),
        orientation_covariance=np.zeros(9),
        angular_velocity=types['geometry_msgs/msg/Vector3'](
            x=float(rates[0]), y=float(rates[1]), z=float(rates[2])),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
        linear_acceleration_covariance=np.r_[-1.0, np.zeros(8)])


def _esc(ns, esc):
    return TYPESTORE.types[itf.ESC_TYPE](
        header=_stamp(ns), name=list(itf.ESC_NAMES), position=np.zeros(0),
        velocity=np.zeros(0), effort=np.asarray(esc, dtype=np.float64))


def _setpoint(ns, r):
    types = TYPESTORE.types
    return types[itf.SETPOINT_TYPE](header=_stamp(ns), vector=types['geometry_msgs/msg/Vector3'](
        x=float(r[0]), y=float(r[1]), z=float(r[2])))


def to_bag(run, scenario, path):
    """Write a flown run as an MCAP rosbag2 folder at `path` (the topics of a graph flight)."""
    bag = BagBuffer()
    period = round(1e9 / scenario.rate_hz)
    # bags hold resolved names
    att, esc, sp = (itf.absolute(t) for t in (itf.ATTITUDE_TOPIC, itf.ESC_TOPIC,
                                              itf.SETPOINT_TOPIC))
    for k in range(len(run['t'])):
        ns = T0_NS + k * period
        bag.records.append((att, itf.ATTITUDE_TYPE, ns, TYPESTORE.serialize_cdr(
            _imu(ns, run['y'][k], run['rates'][k]), itf.ATTITUDE_TYPE)))
        bag.records.append((esc, itf.ESC_TYPE, ns + 1, TYPESTORE.serialize_cdr(
            _esc(ns, run['esc'][k]), itf.ESC_TYPE)))
    if 'applied' in run:       # a serial flight: serial_bridge's /esc_applied (pulses only)
        # stamped as serial_bridge does: the pulses in force at the sample, i.e. the command
        # answering the sample before
        applied = itf.absolute(itf.ESC_APPLIED_TOPIC)
        for k in range(1, len(run['t'])):
            ns = T0_NS + k * period
            bag.records.append((applied, itf.ESC_TYPE, ns + 2, TYPESTORE.serialize_cdr(
                _esc(ns, run['applied'][k - 1]), itf.ESC_TYPE)))
    for t, r in scenario.setpoint_changes():
        ns = T0_NS + round(t * 1e9)
        bag.records.append((sp, itf.SETPOINT_TYPE, T0_NS - 1,
                            TYPESTORE.serialize_cdr(_setpoint(ns, r), itf.SETPOINT_TYPE)))
    return bag.write(path)


def fly_to_bag(path, scenario='identify', plant_params=None, controller='pid', lags=None,
               link='graph', board=None):
    """
    Fly `scenario` with a controller parameter file (name in config/controller or a path).

    Returns the run (see `fly`). plant_params: flat plant parameters (default
    config/plant_sim.yaml); lags, link, board: how the commands reach the stand (see `fly`; a
    serial flight's bag holds /esc_applied too, as serial_bridge's: the pulses in force at each
    sample).
    """
    from quad_scenarios.scenario import load_scenario
    from quad_tuning.batch_eval import default_plant_params
    from .params_file import controller_params
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    variant, gains = controller_params(controller)
    run = fly(sc, default_plant_params() if plant_params is None else plant_params, gains,
              variant, lags=lags, link=link, board=board)
    to_bag(run, sc, path)
    return run


def identification_acceptance(candidates=None, scenario='identify', plant_params=None):
    """
    Return the first controller file of `candidates` that passes the identification's acceptance.

    Acceptance: flown on `scenario` (the batch flight of `fly`, the lockstep graph's order) on
    the stand `plant_params` (default config/plant_sim.yaml), with the scenario's noise, the
    tracking guard (quad_scenarios.tracking_guard, the rule setpoint_player stops a flight by)
    never fires. Candidates default to the tuned PID, then the PID preset; ValueError names
    why each failed when none passes.
    """
    from quad_scenarios.scenario import load_scenario
    from quad_scenarios.tracking_guard import first_loss
    from quad_tuning.batch_eval import default_plant_params
    from .params_file import config_dir, controller_params
    if candidates is None:
        candidates = [config_dir() / 'tuned' / 'pid.yaml',
                      config_dir() / 'controller' / 'pid.yaml']
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    plant = default_plant_params() if plant_params is None else plant_params
    reasons = []
    for path in candidates:
        variant, gains = controller_params(path)
        run = fly(sc, plant, gains, variant)
        reason = first_loss(run['t'], run['r'], run['y'])
        if reason is None:
            return path
        reasons.append(f'{path}: {reason}')
    raise ValueError('no controller file passes the identification flight: ' + '; '.join(reasons))
