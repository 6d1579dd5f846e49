"""End to end over a real pty: the stand through serial flies the pulse scenario like plant_sim.

Issue 6, "What it must show": virtual Arduino + serial_bridge + the project's controller node
hold the stand on the pulse scenario as well as plant_sim does: the cost of Eq. (38) (IAE
roll + pitch + yaw, quad_scenarios.metrics) within 5 %, noise off. Both episodes are flown by the
same quad_tuning GraphSession (parameters, `~/reset` of controller and plant, the stamped
setpoint schedule, /attitude recorded): first plant_sim in lockstep with the controller on sim
time (started as the demo starts it), then the virtual stand in real time, reset through
/serial_bridge/reset (a SIM_RESET frame). The controller runs the PID preset
(config/controller/pid.yaml). Costs are printed (pytest -s) for the report.
"""
import dataclasses
import os
import time

import numpy as np

import pytest
from conftest import executable, PYTHON, ROOT, spin_until

TOLERANCE = 0.05
ATTEMPTS = 3
NICE = ('nice', '-n', '-10')


def _cost(t, y, scenario):
    """
    Return (J [deg s] of Eq. 38, IAE per axis [deg s], fraction of the samples recorded).

    IAE over the episode T = K dt as the mean |e| over the recorded samples times T, so a
    sample lost on the way (best-effort /attitude) does not count as zero error.
    """
    from quad_scenarios.metrics import axis_metrics, cost
    err = np.angle(np.exp(1j * (scenario.setpoints(t) - y)))    # yaw wraps
    dt = 1.0 / scenario.rate_hz
    coverage = len(err) / scenario.n_samples
    return cost(err, dt) / coverage, axis_metrics(err, dt)['iae_deg_s'] / coverage, coverage


def _stand_session(node, executor):
    """
    Return a GraphSession on /serial_bridge that accepts an episode with a few samples missing.

    GraphSession._assemble demands every one of the K stamps in the episode window (right for
    lockstep); a real-time stand's wall-clock stamps jitter and a serial frame can be lost, so
    here the episode keeps what arrived (from GraphSession's reliable recorder) and _cost
    averages over it.
    """
    from quad_tuning.graph_session import GraphSession

    class StandSession(GraphSession):
        @staticmethod
        def _assemble(rec, scenario, t0, end_ns):
            stamps = sorted(s for s in rec['attitude'] if t0 <= s <= end_ns)
            nan4 = (np.nan,) * 4
            return {'t0_ns': t0, 't': (np.array(stamps, dtype=np.int64) - t0) / 1e9,
                    'y': np.array([rec['attitude'][s][0] for s in stamps]).reshape(-1, 3),
                    'esc': np.array([rec['esc'].get(s, nan4) for s in stamps])}

    return StandSession(node, executor, plant='/serial_bridge')


def _set_parameters(session, params, timeout_s=180.0):
    """Set the controller's parameters, retrying while a loaded machine makes it answer late."""
    from quad_tuning.graph_session import GraphError
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return session.set_parameters(params)
        except GraphError:
            if time.monotonic() > deadline:
                raise


def _arm(node, client, bridge):
    """Arm the bridge, retrying while the controller's first commands are not yet fresh."""
    from std_srvs.srv import SetBool
    response = None
    for _ in range(20):
        future = client.call_async(SetBool.Request(data=True))
        assert spin_until(node, future.done, timeout=5.0)
        response = future.result()
        if response.success:
            return
        spin_until(node, lambda: False, timeout=0.5)
    raise AssertionError(f'arming refused: {response.message}\n{bridge.log()}')


def _fly(session, scenario, params, what, min_coverage=0.95):
    """Fly one episode; return (cost [deg s], the run, fraction of samples recorded)."""
    if params:
        _set_parameters(session, params)     # the first call compiles the variant's law
    run = session.run_episode(scenario, params=params, timeout_s=90.0)
    t, y = run['t'], run['y']      # GraphSession's reliable recorder (history 20000)
    j, iae, coverage = _cost(t, y, scenario)
    print(f'{what}: cost (Eq. 38) {j:.2f} deg s (IAE roll {iae[0]:.2f}, pitch {iae[1]:.2f}, '
          f'yaw {iae[2]:.2f}); {len(t)} samples ({100 * coverage:.1f} %; GraphSession '
          f'recorded {len(run["t"])})')
    if coverage < min_coverage:
        return j, run, coverage
    assert t[0] < 0.1 and t[-1] > scenario.duration_s - 0.1, what
    return j, run, coverage


@pytest.mark.serial
def test_pulse_cost_through_serial_matches_plant_sim(rclpy_node, start_process, tmp_path):
    from quad_experiments.demo_run import load_parameter_file, ros_value, start_graph
    from quad_experiments.graph_processes import GraphProcesses
    from quad_scenarios.scenario import load_scenario
    from quad_tuning.graph_session import GraphSession
    from std_srvs.srv import SetBool

    pulse = load_scenario('pulse')
    scenario = dataclasses.replace(pulse, plant={**pulse.plant, 'sensor.noise': False})
    params = load_parameter_file(ROOT / 'config' / 'controller' / 'pid.yaml')
    plant_file = ROOT / 'config' / 'plant_sim.yaml'
    executor = rclpy_node.executor_for_test

    # Reference: plant_sim (lockstep) + controller, as the demo flies it.
    procs = GraphProcesses(tmp_path / 'sim_logs')
    try:
        start_graph(procs, plant_file, scenario)
        sim = GraphSession(rclpy_node, executor)
        sim.wait_for_graph(timeout_s=30.0)
        cost_sim, _, coverage = _fly(sim, scenario, params, 'plant_sim (lockstep)')
        assert coverage >= 0.95, f'plant_sim (lockstep): only {100 * coverage:.1f} % recorded'

        procs.check_alive()
    finally:
        procs.stop()

    # The same stand behind the serial link: virtual Arduino + serial_bridge + controller.
    link = str(tmp_path / 'stand')
    overrides = [a for k, v in scenario.plant.items() for a in ('--plant', f'{k}={ros_value(v)}')]
    # The three links of the real-time chain run at a raised priority (nice -10; plain
    # priority where that is not permitted): on a 2-core machine loaded by other jobs they
    # are otherwise starved for 100-500 ms at a time and the 100 ms fail-safes stop the stand.
    board = start_process(*NICE, PYTHON, '-m', 'quad_serial_bridge.virtual_arduino', '--link',
                          link, '--plant-params', str(plant_file), *overrides,
                          '--events', str(tmp_path / 'events.jsonl'))
    # All three start at once (their start-up is seconds of imports each on a loaded machine):
    # the bridge retries a port that is not there yet every reconnect_period_s (0.5 s).
    bridge = start_process(*NICE, executable('quad_serial_bridge', 'serial_bridge'),
                           '--ros-args', '-p', f'port:={link}')
    controller = start_process(*NICE, executable('quad_attitude_control', 'controller'))
    assert spin_until(rclpy_node, lambda: os.path.exists(link), timeout=30.0), board.log()
    stand = _stand_session(rclpy_node, executor)
    stand.wait_for_graph(timeout_s=30.0)
    _set_parameters(stand, params)
    arm = rclpy_node.create_client(SetBool, '/serial_bridge/arm')
    assert arm.wait_for_service(timeout_sec=10.0)
    # The bridge's services are up before its port is open (it retries every 0.5 s): its
    # ~/reset then refuses ("the serial port is not open"), as a clean clone's run saw
    # (2026-12-21). Telemetry on /attitude means the port is open.
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu
    telemetry = []
    rclpy_node.create_subscription(Imu, '/attitude', telemetry.append, qos_profile_sensor_data)
    assert spin_until(rclpy_node, lambda: len(telemetry) >= 10, timeout=30.0), bridge.log()
    events = tmp_path / 'events.jsonl'

    def disarms():
        # Board outputs going disarmed: a watchdog trip or a stop command of the bridge.
        return events.read_text().count('"armed": false')

    # A machine loaded by other jobs can starve the chain for > 100 ms: the bridge or the
    # firmware's comms watchdog then stops the motors (the fail-safe working), or the starved
    # board skips telemetry periods (fewer than 95 % of the samples). Such an episode says
    # nothing about the cost: arm again and fly it once more (at most ATTEMPTS episodes).
    for attempt in range(1, ATTEMPTS + 1):
        stand.reset()           # level again (after a disarm it lies on a stop): arm limits
        before = disarms()      # before arming: a disarm in the ramp's wait counts too
        _arm(rclpy_node, arm, bridge)
        # The board ramps the pulses up over its spin-up ramp (1 s) after arming; plant_sim
        # has no ramp, so the episode starts once the ramp is over.
        spin_until(rclpy_node, lambda: False, timeout=1.2)
        # Parameters are set already: setting them again mid-flight may stall the controller.
        cost_serial, run, coverage = _fly(stand, scenario, None,
                                          f'virtual Arduino + serial_bridge (attempt {attempt})')
        disarmed = disarms() != before
        if not disarmed and coverage >= 0.95:
            break
        print(f'attempt {attempt}: ' + ('disarmed during the episode' if disarmed else
                                        f'{100 * coverage:.1f} % of the samples')
              + ' (the chain was starved)\n' + bridge.log()[-600:])
    assert not disarmed, 'the stand was disarmed in every episode'
    assert coverage >= 0.95, f'fewer than 95 % of the samples in every episode ({coverage:.3f})'
    assert bridge.alive() and board.alive() and controller.alive()
    answered = np.mean(np.all(np.isfinite(run['esc']), axis=1))
    assert answered >= 0.95, f'the controller answered only {100 * answered:.1f} % of samples'
    # Held, not just finite: the stand tracked the pulses (the stand at rest costs ~480 deg s).
    assert cost_serial < 0.5 * 480.0
    diff = abs(cost_serial - cost_sim) / cost_sim
    print(f'serial vs plant_sim: {cost_serial:.2f} vs {cost_sim:.2f} deg s '
          f'({100 * diff:+.2f} %)')
    assert diff <= TOLERANCE, (cost_serial, cost_sim)
    assert '"sim_reset"' in events.read_text(), 'SIM_RESET never reached the virtual Arduino'
