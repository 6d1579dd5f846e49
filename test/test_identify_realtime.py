"""
The real-stand identification path, flown as docs/your_stand.md says, with the truth known.

GIVEN the virtual Arduino (real time, the default stand config/plant_sim.yaml: the truth) behind
the real serial_bridge over a pty, the controller flying a gain set that passes the
identification flight's acceptance (quad_identification.flight.identification_acceptance: the
batch flight of config/scenarios/identify.yaml on the default stand never loses tracking), armed
through /serial_bridge/arm, WHEN `ros2 bag record` is started and then `setpoint_player
scenario:=identify` flies the 60 s scenario THEN the bag holds the whole setpoint schedule, and
`python -m quad_identification --command-lag-ms auto` (as docs/your_stand.md says for a stand
flown in real time) either lands every fitted parameter within its 95 % CI of the truth (exit 0)
or refuses with the reason (exit 2, one `error:` line) - never a wrong twin with exit 0 (issue
26: ixx +3.6 %, K_tm +5.7 %, CIs excluding the truth, exit 0).

The flight is tried up to ATTEMPTS times until one is clean (the scenario finished, no
disarm, the board missed at most MAX_MISSED of its periods); the outcome printed (pytest -s)
says which branch ran, why, and the load. Before the bridge stamped /attitude with the board's
sample time (clock_map), every flight here was refused for 8.8 % "missing" samples (batched
frames shared a receipt stamp). Since, a clean flight's fit is refused because it does not
explain the flight (worst residual 5.7-16.6x the hold's noise): the within-CI branch is not
reached on a realtime flight. The cause, measured 2026-12-21 (docs/your_stand.md): each
command reaches the board at its own time, 2-9 ms after its sample (median 4 ms), and the
pivot's stick-slip makes a millisecond matter; a constant lag, fitted (auto), does not explain
it (5.8x), and no recording carries each command's time. The same flight with the board's
`--apply tick` (commands held from the sample, as lockstep) is explained (< 2x) but its CIs
are too narrow for the truth (ixx -0.09 % +- 0.07 %); unit tests in quad_identification show
both mechanisms on batch flights (a steady 5 ms lag: found and within the CIs; lags that vary
per command: refused).

A flight that is not clean is identified too: it must be refused (CI, 2026-12-21, parallel
pass: both flights disarmed on the bridge's 100 ms telemetry fail-safe, the second at 48 s, and
identify fitted the hold flown with the motors stopped, exit 0, the truth 2-118 CIs away; the
recording now reads the board's armed flag from /esc_applied and refuses it).
"""
import os
import signal
import subprocess
import sys

import pytest

from conftest import executable, PYTHON, ROOT, spin_until
from test_serial_e2e import _arm

ATTEMPTS = 2
MAX_MISSED = 30        # board periods missed (of ~3100): a few short gaps, fitted around
NICE = ('nice', '-n', '-10')
PLANT_FILE = ROOT / 'config' / 'plant_sim.yaml'
TOPICS = ('/attitude', '/esc_command', '/attitude_setpoint', '/controller/state',
          '/esc_applied')


def _stop(proc, timeout=30):
    proc.send_signal(signal.SIGINT)
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.communicate()


def fly_identification(rclpy_node, start_process, tmp_path, gains_file, apply='arrival'):
    """Fly identify.yaml through the bridge as the docs say; return (bag, player log, board)."""
    from std_srvs.srv import SetBool
    link = str(tmp_path / 'stand')
    events = tmp_path / 'events.jsonl'
    board = start_process(*NICE, PYTHON, '-m', 'quad_serial_bridge.virtual_arduino', '--link',
                          link, '--plant-params', str(PLANT_FILE), '--events', str(events),
                          '--apply', apply)
    assert spin_until(rclpy_node, lambda: os.path.exists(link), timeout=30.0), board.log()
    bridge = start_process(*NICE, executable('quad_serial_bridge', 'serial_bridge'),
                           '--ros-args', '--params-file',
                           str(ROOT / 'config' / 'serial_bridge.yaml'), '-p', f'port:={link}')
    controller = start_process(*NICE, executable('quad_attitude_control', 'controller'),
                               '--ros-args', '--params-file', str(gains_file))
    arm = rclpy_node.create_client(SetBool, '/serial_bridge/arm')
    assert arm.wait_for_service(timeout_sec=30.0), bridge.log()
    assert spin_until(rclpy_node, lambda: rclpy_node.count_publishers('/esc_command') > 0, 60.0)
    _arm(rclpy_node, arm, bridge)
    armed_at = events.read_text().count('"armed": false')
    bag = tmp_path / 'identify'
    rec = subprocess.Popen([sys.executable, '-m', 'ros2cli_lite', 'bag', 'record', '-o',
                            str(bag), *TOPICS], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    spin_until(rclpy_node, lambda: False, timeout=3.0)        # the recorder subscribes
    # Not niced: the player sends its schedule ahead of time (transient local), so it is not
    # time-critical; at -10 its start-up competed with the flight's processes (2 of the 4
    # 100 ms stalls, bridge disarms, of flights at load 10-14 came during its start-up).
    # As the docs: the player waits for the controller's reader itself (wait_for_nodes). When
    # it started on the first matched reader, the recorder matched first and the controller
    # (volatile, matched later) missed the whole schedule: a "clean" flight that held level
    # (clean clone of bec04cc, UDP discovery: roll moved 0.43 deg, "roll was never excited").
    player = start_process(executable('quad_scenarios', 'setpoint_player'),
                           '--ros-args', '-p', 'scenario:=identify')
    done = spin_until(rclpy_node, lambda: "finished" in player.log()
                      or not player.alive(), timeout=150.0)
    spin_until(rclpy_node, lambda: False, timeout=1.0)
    _, err = _stop(rec)
    assert rec.returncode == 0, err
    disarmed = events.read_text().count('"armed": false') - armed_at
    for proc in (player, controller, bridge, board):
        proc.stop()
    return bag, player, done, disarmed, missed_periods(events)


def missed_periods(events):
    """Return how many 20 ms periods the virtual board missed (woke too late to sample)."""
    import json
    lines = [json.loads(line) for line in events.read_text().splitlines() if line.strip()]
    return sum(e.get('periods', 0) for e in lines if e.get('event') == 'ticks_missed')


def _identify(bag, out):
    """Run the CLI as docs/your_stand.md says; return (exit status, its error lines, report)."""
    import json
    ident = subprocess.run([sys.executable, '-m', 'quad_identification', str(bag), '--out',
                            str(out), '--command-lag-ms', 'auto'],
                           capture_output=True, text=True, timeout=600)
    print(ident.stdout[-3000:], ident.stderr[-1500:])
    assert 'no /attitude_setpoint' not in ident.stderr      # the schedule is in the bag now
    errors = [line for line in ident.stderr.splitlines() if line.startswith('error: ')]
    if ident.returncode != 0:
        assert ident.returncode == 2 and len(errors) == 1, ident.stderr
        return 2, errors, None
    return 0, errors, json.loads(out.with_suffix('.report.json').read_text())


def assert_within_cis(report, out):
    """
    Assert the twin's parameters hold the truth (config/plant_sim.yaml) within their CIs.

    11 parameters, each with a 95 % CI: even exact CIs leave one or more outside in 43 % of
    flights, three or more in 1.5 %. So: at most 2 beyond 1.96 sigma, none beyond 4 (the
    wrong twins of issue 26 were 8-23 sigma off), the inertias within 5 %.
    """
    from quad_identification import fit
    from quad_identification.params_file import load_plant_params
    from quad_plant_sim.params import resolve
    from quad_tuning.batch_eval import default_plant_params
    truth = resolve(default_plant_params())
    z = {n: abs(p['value'] - truth[n]) / (p['ci95'] / 1.96)
         for n, p in report['parameters'].items()}
    assert max(z.values()) < 4.0 and sum(v > 1.96 for v in z.values()) <= 2, \
        f'identify exited 0 with the truth outside the CIs: {z}'
    twin = resolve(load_plant_params(out))
    for name in fit.INERTIAS:
        assert abs(twin[name] / truth[name] - 1) <= 0.05, name
    return z


def _clean(player, done, disarmed, missed):
    return done and player.proc.returncode in (None, 0) and not disarmed and missed <= MAX_MISSED


def test_identify_a_realtime_flight_through_the_bridge(rclpy_node, start_process, tmp_path):
    from quad_identification.flight import identification_acceptance
    gains = identification_acceptance()
    print(f'flying {gains}')
    for attempt in range(1, ATTEMPTS + 1):
        run_dir = tmp_path / f'attempt{attempt}'
        run_dir.mkdir()
        bag, player, done, disarmed, missed = fly_identification(
            rclpy_node, start_process, run_dir, gains)
        clean = _clean(player, done, disarmed, missed)
        print(f'attempt {attempt}: finished={done} disarms={disarmed} board periods missed='
              f'{missed} clean={clean} load={os.getloadavg()[0]:.1f}\n{player.log()[-800:]}')
        if clean:
            break
    out = tmp_path / 'plant_sim.rt.yaml'
    rc, errors, report = _identify(bag, out)
    if rc != 0:
        if clean:   # a whole flight was recorded: only the fit itself may be refused
            assert 'does not explain' in errors[0], errors[0]
        print(f'branch: refused (clean flight: {clean}): {errors[0][:160]}')
        return
    z = assert_within_cis(report, out)
    print(f'branch: within CIs (clean flight: {clean}): {z}')


# In the serial pass: beside the parallel pass's demos (load 7) both of its flights disarmed on
# the bridge's 100 ms telemetry fail-safe (clean clone cc25, 2026-12-21), and a flight that is
# not clean cannot show the CIs.
@pytest.mark.serial
def test_identify_a_realtime_flight_whose_commands_hold_from_their_sample(
        rclpy_node, start_process, tmp_path):
    """
    The same path with the virtual board's `--apply tick`: each command holds from the sample it
    answers (as in lockstep), so the command lag is exactly 0 and the rest of the real-time
    path is what is tested - the pty, serial_bridge's whole-microsecond commands and its
    stamps, DDS, `ros2 bag record`, the identification of a serial flight (/esc_applied in the
    bag: --link auto reads it as one). THEN the twin lands within its CIs (measured 2026-12-21,
    load 0.6: 0.98x the hold's noise, |z| <= 1.6; fitted with the unrounded commands it was
    1.97x, exit 0, the truth up to 23 sigma away). A flight the fit refuses is flown once more
    (a command later than the next sample holds a period late here); refused twice fails.
    """
    from quad_identification.flight import identification_acceptance
    gains = identification_acceptance()
    refusals = []
    for attempt in range(1, ATTEMPTS + 1):
        run_dir = tmp_path / f'attempt{attempt}'
        run_dir.mkdir()
        bag, player, done, disarmed, missed = fly_identification(
            rclpy_node, start_process, run_dir, gains, apply='tick')
        clean = _clean(player, done, disarmed, missed)
        print(f'attempt {attempt}: clean={clean} missed={missed} load={os.getloadavg()[0]:.1f}')
        if not clean:
            refusals.append(f'flight not clean (finished={done}, disarms={disarmed}, '
                            f'missed={missed})')
            continue
        out = run_dir / 'plant_sim.rt.yaml'
        rc, errors, report = _identify(bag, out)
        if rc == 0:
            assert report['link'] == 'serial' and report['command_lag_ms'] == 0.0, report
            z = assert_within_cis(report, out)
            print(f'within CIs on attempt {attempt}: {z}')
            return
        refusals.append(errors[0][:200])
    raise AssertionError(f'no realtime flight with the commands held from their sample was '
                         f'identified: {refusals}')
