"""
`make hil` / `python -m quad_experiments.hil`: the paper's HIL experiment through the serial link.

Every variant flies the demo's scenario (pulse) on held-out noise seeds (1000.., the demo's
graph seed first) through the stand's whole software path, in real time:
controller -> serial_bridge -> pseudo-terminal at 115200 baud -> the board -> telemetry ->
serial_bridge -> /attitude. The board is (--path):
  hil  the virtual Arduino (quad_serial_bridge.virtual_arduino: the firmware's rules in Python
       and the stand model of plant_sim, one noise seed per process);
  fil  the compiled firmware quad_stand.elf in simavr (quad_serial_bridge.fil_board), its
       simulated MPU6050 fed by the same stand model, its D4..D7 pulse widths driving it.
Each episode: the controller is set to the variant, the stand reset (SIM_RESET), the bridge
armed, the spin-up ramp (1 s) waited out, the scenario played; /attitude, /attitude_setpoint,
/esc_command, /controller/state and /esc_applied (the pulses the board applied) go into one
MCAP rosbag2 per variant and seed. An episode the loaded machine starved is flown again
(3 attempts): a disarm in flight (the bridge's fail-safes or the board's comms watchdog), a
stop command of the controller's own /attitude watchdog (an /esc_command with a zero stamp:
the bridge stays armed and flies it), a lockstep timeout of fil_board (FIL: no answer to a
frame within 2 s of wall time), under 95 % of the samples or the board armed in under 95 % of
its frames (`episode_problems`). An accepted episode with a sample missing at this process is
marked in the report (its samples column), never averaged in unseen.
Writes <out>/report.md and report.json (the Table 5 analog with 95 % CIs over the seeds, beside
the batch simulation on the same seeds), fig9_attitude.png (attitude tracking, first seed),
fig10_esc_applied.png (pulses the board applied, first seed) and bags/<variant>_s<seed>/.
"""
import argparse
import dataclasses
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from quad_attitude_control import wire
from quad_attitude_control.paths import config_dir, results_dir
from quad_attitude_control.ros_domain import loopback_transport
from quad_experiments import figures, report, stats
from quad_experiments.demo_run import DEMO_SEED, ros_value, versions
from quad_scenarios.metrics import axis_metrics
from quad_scenarios.scenario import load_scenario

ATTEMPTS = 3
MIN_COVERAGE = 0.95
RAMP_WAIT_S = 1.2           # the board's spin-up ramp (1 s) after arming, and a margin
SETTLE_DEG = 0.2            # the board's roll and pitch read level within this after a reset,
SETTLE_SAMPLES = 10         # for this many samples in a row (0.2 s at 50 Hz),
SETTLE_TIMEOUT_S = 10.0     # or this much node time has passed (then a warning; flown anyway)
NICE = ('nice', '-n', '-10')    # the real-time chain at a raised priority where permitted
BOARDS = {'hil': 'virtual_arduino', 'fil': 'fil_board'}


def episode_name(variant, seed, repeat=1):
    """Return an episode's name in the report and its bag's folder: <variant>_s<seed>[_r<n>]."""
    return f'{variant}_s{seed}' + (f'_r{repeat}' if repeat > 1 else '')


def episode_metrics(run, scenario):
    """
    Return {axis: {iae, mae, rmse}} and 'J' [deg s] of one real-time episode.

    IAE over the episode T = K dt is the mean |e| over the recorded samples times T, so a
    sample lost on the way (best-effort link) does not count as zero error.
    """
    err = np.angle(np.exp(1j * (run['r'] - run['y'])))
    dt = 1.0 / scenario.rate_hz
    coverage = len(err) / scenario.n_samples
    m = axis_metrics(err, dt)
    out = {axis: {'iae': float(m['iae_deg_s'][i] / coverage), 'mae': float(m['mae_deg'][i]),
                  'rmse': float(m['rmse_deg'][i])} for i, axis in enumerate(report.AXES)}
    out['J'] = float(sum(out[a]['iae'] for a in report.AXES))
    out['coverage'] = float(coverage)
    return out


def episode_problems(metrics, disarms, watchdog_stops, lockstep_timeouts=0):
    """
    Return (why the episode must be flown again, or None; a mark for the report, or None).

    metrics: episode_metrics (+ 'armed_fraction'); disarms: the board's disarms in flight;
    watchdog_stops: /esc_command stops of the controller's /attitude watchdog (zero stamp)
    while recording; lockstep_timeouts: fil_board's waits for an answer that ran out.
    """
    why = []
    if disarms:
        why.append(f'disarmed in flight ({disarms}x)')
    if watchdog_stops:
        why.append(f'{watchdog_stops} stop command(s) of the controller\'s /attitude watchdog')
    if lockstep_timeouts:
        why.append(f'{lockstep_timeouts} lockstep wait(s) for the controller ran out')
    if metrics is not None:
        if metrics['coverage'] < MIN_COVERAGE:
            why.append(f'{100 * metrics["coverage"]:.1f} % of the samples')
        if metrics.get('armed_fraction', 1.0) < MIN_COVERAGE:
            why.append(f'armed in {100 * metrics["armed_fraction"]:.1f} % of the board\'s frames')
    mark = None
    if metrics is not None and metrics['coverage'] < 1.0:
        mark = f'{100 * (1.0 - metrics["coverage"]):.1f} % of the samples missing here'
    return ('; '.join(why) or None), mark


class Stand:
    """The board process, serial_bridge and the controller of one noise seed (real time)."""

    def __init__(self, path, out, plant_file, scenario, seed, sim_time=False, controller=(),
                 board_args=()):
        """
        Start the three processes (logs in out/logs/<path>_s<seed>/).

        sim_time: the board publishes its simulated time on /clock and the bridge and the
        controller run on it (FIL where simavr cannot keep real time); controller: extra
        controller parameters, 'name:=value'; board_args: more options of the board process.
        """
        from quad_experiments.graph_processes import executable, GraphProcesses
        self.procs = GraphProcesses(out / 'logs' / f'{path}_s{seed}')
        self.link = str(Path(self.procs.log_dir) / 'stand')
        self.events = Path(self.procs.log_dir) / 'events.jsonl'
        if self.events.exists():
            self.events.unlink()
        plant = dict(scenario.plant, **{'sensor.seed': int(seed)})
        overrides = [a for k, v in plant.items() for a in ('--plant', f'{k}={ros_value(v)}')]
        board = [str(executable('quad_serial_bridge', BOARDS[path])), '--link', self.link,
                 '--plant-params', str(plant_file), *overrides, '--events', str(self.events),
                 *(['--clock'] if sim_time else []), *board_args]
        sim = ['-p', 'use_sim_time:=true'] if sim_time else []
        # The bridge's own fail-safes count wall time: on simulated time running at 0.1-0.4x
        # real time, 50 Hz telemetry comes every 50-200 ms of wall time, so they are widened
        # to their ceiling (2 s); the firmware's comms watchdog (100 ms) runs on simulated time.
        slack = ['-p', 'telemetry_timeout_s:=2.0', '-p', 'command_timeout_s:=2.0'] \
            if sim_time else []
        self.procs.start_argv('board', [*NICE, *board])
        deadline = time.monotonic() + 120.0
        while not os.path.exists(self.link):
            self.procs.check_alive()
            if time.monotonic() > deadline:
                raise RuntimeError(f'the board made no serial port {self.link} in 120 s.')
            time.sleep(0.1)
        self.procs.start_argv('serial_bridge', [
            *NICE, str(executable('quad_serial_bridge', 'serial_bridge')), '--ros-args',
            '-p', f'port:={self.link}', *sim, *slack])
        self.procs.start_argv('controller', [
            *NICE, str(executable('quad_attitude_control', 'controller')), '--ros-args', *sim,
            *(a for kv in controller for a in ('-p', kv))])

    def _events(self, name):
        if not self.events.exists():
            return []
        return [e for e in (json.loads(line) for line in self.events.read_text().splitlines()
                            if f'"{name}"' in line) if e.get('event') == name]

    def disarms(self, sim_window_s=None):
        """
        Return how often the board's outputs went disarmed (watchdog trip or stop).

        sim_window_s: (t0, t1) [s] of the board's simulated time (FIL): only those inside.
        """
        return sum(1 for e in self._events('outputs') if not e['armed'] and (
            sim_window_s is None or sim_window_s[0] <= e.get('sim_t', -1.0) <= sim_window_s[1]))

    def lockstep_timeouts(self, sim_window_s):
        """Return how many of fil_board's lockstep waits in (t0, t1) [s] ran out (FIL)."""
        return sum(1 for e in self._events('lockstep_timeout')
                   if sim_window_s[0] <= e['sim_t'] <= sim_window_s[1])

    def command_latency_ms(self, stamps_ns):
        """
        Return [ms] from each /attitude stamp to the board reading the command that followed.

        The board's events carry time.monotonic(); the stamps are ROS wall time (CLOCK_REALTIME
        on this machine): the offset between the two clocks is read here, once.
        """
        if not self.events.exists() or not len(stamps_ns):
            return []
        offset_ns = time.time_ns() - time.monotonic_ns()
        stamps = np.sort(np.asarray(stamps_ns, dtype=np.int64))
        out = []
        for line in self.events.read_text().splitlines():
            if '"command"' not in line:
                continue
            t_ns = int(json.loads(line)['t'] * 1e9) + offset_ns
            i = np.searchsorted(stamps, t_ns) - 1
            if 0 <= i < len(stamps) and t_ns - stamps[i] < 20_000_000 * 5:
                out.append((t_ns - stamps[i]) * 1e-6)
        return out

    def speed(self):
        """Return {'realtime_factor': the board's median per-second factor} (FIL), else {}."""
        if not self.events.exists():
            return {}
        f = [json.loads(line).get('realtime_factor') for line in
             self.events.read_text().splitlines() if '"speed"' in line]
        f = [x for x in f if x is not None]
        return {'realtime_factor': float(np.median(f)), 'realtime_factor_min': float(min(f))} \
            if f else {}

    def stop(self):
        """Stop the three processes."""
        self.procs.stop()


class Flight:
    """This process's node: a GraphSession on /serial_bridge, the arm client, /esc_applied."""

    def __init__(self, node, executor):
        """Create the session (5 % of samples may be missing: a real-time link) and clients."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_srvs.srv import SetBool
        from quad_attitude_control import interface as itf
        from quad_tuning.graph_session import GraphSession
        self.node, self.executor = node, executor
        self.sim_time = node.get_parameter('use_sim_time').value
        self.session = GraphSession(node, executor, plant='/serial_bridge')
        self.session.max_missing_fraction = 1.0 - MIN_COVERAGE
        self.arm_client = node.create_client(SetBool, '/serial_bridge/arm')
        from geometry_msgs.msg import Vector3Stamped
        self.hold_pub = node.create_publisher(
            Vector3Stamped, itf.SETPOINT_TOPIC,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self.topic = itf.absolute(itf.ESC_APPLIED_TOPIC, node.get_namespace())
        self.applied = []       # (stamp [ns], CDR bytes) while recording
        self.rejected = []      # {variant, attempt, why} of every episode flown again
        self.recording = False
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(JointState, self.topic, self._on_applied, qos, raw=True)
        # Latency per hop (wall clock; the bridge stamps /attitude with the frame's start):
        # board frame -> /attitude here, and /attitude stamp -> /esc_command here.
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import Imu
        self.watchdog_stops = 0     # zero-stamp /esc_command (the controller's watchdog stop)
        node.create_subscription(JointState, itf.absolute(itf.ESC_TOPIC, node.get_namespace()),
                                 self._on_esc, QoSProfile(depth=100,
                                                          reliability=ReliabilityPolicy.RELIABLE),
                                 raw=True)
        self.hops = {'frame_to_attitude_ms': [], 'attitude_to_esc_command_ms': []}
        self.level_run = 0          # /attitude samples in a row with roll, pitch within SETTLE_DEG
        node.create_subscription(Imu, itf.absolute(itf.ATTITUDE_TOPIC, node.get_namespace()),
                                 self._on_attitude, qos_profile_sensor_data)
        for msgtype, topic, key in ((Imu, itf.ATTITUDE_TOPIC, 'frame_to_attitude_ms'),
                                    (JointState, itf.ESC_TOPIC, 'attitude_to_esc_command_ms')):
            node.create_subscription(msgtype, itf.absolute(topic, node.get_namespace()),
                                     self._hop(key), qos_profile_sensor_data, raw=True)

    def _hop(self, key):
        def record(data):
            if self.recording and not self.sim_time:
                self.hops[key].append((time.time_ns() - wire.stamp_ns(data)) * 1e-6)
        return record

    def _on_attitude(self, msg):
        from quad_attitude_control.interface import quaternion_to_euler
        o = msg.orientation
        roll, pitch, _ = quaternion_to_euler(o.x, o.y, o.z, o.w)
        level = max(abs(roll), abs(pitch)) <= np.radians(SETTLE_DEG)
        self.level_run = self.level_run + 1 if level else 0

    def settle(self, log=sys.stderr):
        """
        After the stand's reset: wait until the board's own estimate reads the stand level.

        An episode ends with the stand wherever the scenario left it (pulse: 15 deg of roll);
        the reset puts the plant back at rest, level, in one step, which the firmware's
        complementary filter sees only through its accelerometer path (tau 0.5 s). Armed at
        once, the controller (running while the stand is disarmed) had integrated that decay
        - 15 deg over 0.5 s, Ki 1.2 on roll - and the arming flew the stand to -12 deg: 4 s PID
        episodes on one FIL board cost 4.55, 5.88, 6.04 deg s, the first one on a fresh board
        (2026-12-21). Waits for SETTLE_SAMPLES samples in a row within SETTLE_DEG (the noise
        is ~0.05 deg), at most SETTLE_TIMEOUT_S of node time (then a warning: the stand may
        rest tilted); the caller then resets the controller again. Return whether it settled.
        """
        self.level_run = 0
        clock = self.node.get_clock()
        end = clock.now().nanoseconds + int(SETTLE_TIMEOUT_S * 1e9)
        deadline = time.monotonic() + 3 * SETTLE_TIMEOUT_S + 30.0
        while self.level_run < SETTLE_SAMPLES:
            if clock.now().nanoseconds > end or time.monotonic() > deadline:
                log.write(f'  warning: the board did not read the reset stand level within '
                          f'{SETTLE_DEG} deg in {SETTLE_TIMEOUT_S:.0f} s; flying anyway.\n')
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def _on_esc(self, data):
        if self.recording and not wire.stamp_ns(data):
            self.watchdog_stops += 1

    def _on_applied(self, data):
        if self.recording:
            self.applied.append((wire.stamp_ns(data), bytes(data)))

    def spin(self, seconds):
        """Spin this node for `seconds`."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def spin_node_time(self, seconds, timeout_s=120.0):
        """Spin for `seconds` of this node's clock (simulated time under use_sim_time)."""
        clock = self.node.get_clock()
        end = clock.now().nanoseconds + int(seconds * 1e9)
        deadline = time.monotonic() + timeout_s
        while clock.now().nanoseconds < end and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def hold(self, setpoint, timeout_s=5.0):
        """
        Make `setpoint` (roll, pitch, yaw) [rad] the controller's setpoint now (a zero stamp).

        Before each attempt's arming: the stand flies the spin-up ramp at the episode's first
        setpoint, not at the one the last episode (or a refused attempt) ended on. Otherwise
        the ramp flew the stand to that attitude, the episode's reset put the stand back at
        rest while the firmware's complementary filter kept its estimate of the tilt (FIL: it
        cannot see the reset), and the episode began with a tilt error that decays at the
        filter's 0.5 s (issue 24: 5.5 instead of 2.3 deg s, PID, 4 s, after a refused attempt).
        """
        from geometry_msgs.msg import Vector3Stamped
        deadline = time.monotonic() + timeout_s
        while not self.hold_pub.get_subscription_count() and time.monotonic() < deadline:
            self.spin(0.05)     # (a message before the controller matched would be lost)
        msg = Vector3Stamped()
        msg.vector.x, msg.vector.y, msg.vector.z = (float(a) for a in setpoint)
        self.hold_pub.publish(msg)
        from rclpy.duration import Duration
        if not self.hold_pub.wait_for_all_acked(Duration(seconds=timeout_s)):
            raise RuntimeError('the controller did not take the setpoint before arming.')

    def arm(self, on, attempts=20):
        """Arm (on) or disarm the bridge; return its answer (arming retried while refused)."""
        from std_srvs.srv import SetBool
        response = None
        for _ in range(attempts if on else 1):
            future = self.arm_client.call_async(SetBool.Request(data=on))
            self.executor.spin_until_future_complete(future, timeout_sec=10.0)
            response = future.result()
            if response is not None and response.success:
                return response
            self.spin(0.5)
        if on:
            raise RuntimeError('serial_bridge refused arming: '
                               + (response.message if response else 'no answer'))
        return response

    def fly(self, stand, scenario, variant, log=sys.stderr, timeout_s=None):
        """Fly one episode of `variant`; return (run, metrics, attempts used)."""
        timeout_s = timeout_s or scenario.duration_s + 60.0
        from quad_tuning.graph_session import GraphError
        deadline = time.monotonic() + 180.0
        while True:     # the first set compiles the variant's law: a loaded machine answers late
            try:
                self.session.set_parameters({'variant': variant})
                break
            except GraphError:
                if time.monotonic() > deadline:
                    raise
        first = scenario.setpoints(np.zeros(1))[0]
        for attempt in range(1, ATTEMPTS + 1):
            self.hold(first)
            self.session.reset()
            if self.settle(log):
                self.session.reset()    # the controller integrated the estimate's decay
            self.arm(True)
            self.spin_node_time(RAMP_WAIT_S)
            before = stand.disarms()
            self.applied, self.recording, self.watchdog_stops = [], True, 0
            try:
                run = self.session.run_episode(scenario, timeout_s=timeout_s, attempts=1)
                error = None
            except GraphError as exc:
                run, error = None, str(exc)
            self.recording = False
            if run is not None and self.sim_time:
                # the board's simulated time of the episode (FIL): after its last sample the
                # loop may wait on this process, which is not the flight
                window = (run['t0_ns'] * 1e-9, run['t0_ns'] * 1e-9 + run['t'][-1])
                disarms, timeouts = stand.disarms(window), stand.lockstep_timeouts(window)
            else:
                disarms, timeouts = stand.disarms() - before, 0
            stops = self.watchdog_stops
            self.arm(False)
            m = None
            if run is not None:
                m = episode_metrics(run, scenario)
                self._attach_applied(run)
                m['armed_fraction'] = float(np.mean(run['applied']['armed'])) if len(
                    run['applied']['t']) else 0.0
            why, mark = episode_problems(m, disarms, stops, timeouts)
            why = why if run is not None else error
            if why is None:
                m['mark'] = mark
                if not self.sim_time:
                    self.hops.setdefault('attitude_to_board_command_ms', []).extend(
                        stand.command_latency_ms(run['t0_ns'] + np.round(run['t'] * 1e9)))
                return run, m, attempt
            self.rejected.append({'variant': variant, 'attempt': attempt, 'why': why})
            log.write(f'  attempt {attempt}: {why} (the chain was starved); flying it again.\n')
            stand.procs.check_alive()
        raise RuntimeError(f'{variant}: no complete episode in {ATTEMPTS} attempts.')

    def _attach_applied(self, run):
        """Put /esc_applied into the run's bag and as run['applied'] (t [s], esc [K,4] us)."""
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import JointState
        from quad_attitude_control import interface as itf
        t0 = run['t0_ns']
        end = t0 + round(run['t'][-1] * 1e9)
        t, esc, armed = [], [], []
        for stamp, data in self.applied:
            if t0 <= stamp <= end:
                run['bag'].add(self.topic, 'sensor_msgs/msg/JointState', stamp, data)
                msg = deserialize_message(data, JointState)
                t.append((stamp - t0) / 1e9)
                esc.append(tuple(msg.effort[:len(itf.ESC_NAMES)]))
                armed.append(bool(msg.effort[len(itf.ESC_NAMES)]))
        run['applied'] = {'t': np.array(t), 'esc': np.array(esc).reshape(-1, 4),
                          'armed': np.array(armed, dtype=bool)}
        from quad_logging.bag import bag_qos
        run['bag'].qos[self.topic] = [bag_qos(info.qos_profile) for info in
                                      self.node.get_publishers_info_by_topic(self.topic)]


def sim_costs(scenario_name, variants, seeds, plant_file):
    """Return {variant: J [S] deg s} of the batch simulation (= the DDS graph) on `seeds`."""
    from quad_experiments import seed_study
    from quad_experiments.gains import gains
    study = seed_study.SeedStudy(scenario_name, seed_study.plant_file_params(plant_file), seeds)
    return {v: np.asarray(study.run(v, gains(v)[0])['J'], dtype=float) for v in variants}


def summarise(metrics, sim=None):
    """Return {variant: {'J': CI, axis: {m: CI}, 'sim_J': CI, 'diff_J': paired}} over seeds."""
    out = {}
    for variant, rows in metrics.items():
        s = {'J': stats.mean_ci([r['J'] for r in rows]),
             'J_per_seed': [r['J'] for r in rows],
             'attempts': [r['attempts'] for r in rows]}
        for axis in report.AXES:
            s[axis] = {m: stats.mean_ci([r[axis][m] for r in rows]) for m in report.METRICS}
        if sim is not None and variant in sim and 2 <= len(rows) == len(sim[variant]):
            s['sim_J'] = stats.mean_ci(sim[variant])
            s['sim_J_per_seed'] = [float(x) for x in sim[variant]]
            s['diff_J'] = stats.paired(np.array(s['J_per_seed']), sim[variant])
        elif sim is not None and variant in sim:
            s['sim_J_per_seed'] = [float(x) for x in sim[variant]]
        out[variant] = s
    return out


def _ci(c, digits=2):
    if c['n'] < 2:
        return f"{c['mean']:.{digits}f}"
    return f"{c['mean']:.{digits}f} ± {c['half']:.{digits}f}"


def markdown_table(summary, path_name):
    """Return the Table 5 analog (mean ± 95 % CI over the seeds) as Markdown."""
    head = ['controller', f'J {path_name} [deg s]', 'J sim [deg s]'] + [
        f'{a} {m.upper()} [{report.UNITS[m]}]' for a in report.AXES for m in report.METRICS]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for variant in [v for v in report.ALL_VARIANTS if v in summary]:
        s = summary[variant]
        sim = _ci(s['sim_J']) if 'sim_J' in s else ', '.join(
            f'{x:.2f}' for x in s.get('sim_J_per_seed', [])) or 'n/a'
        cells = [report.LABELS[variant], _ci(s['J']), sim] + [
            _ci(s[a][m], 3) for a in report.AXES for m in report.METRICS]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def write_outputs(out, path_name, runs, metrics, sim, settings):
    """Write bags, Fig. 9, Fig. 10 (applied pulses), report.json and report.md; return summary."""
    for (variant, seed, rep), run in runs.items():
        run['bag'].write(out / 'bags' / episode_name(variant, seed, rep))
    first = min(s for _, s, _ in runs)
    shown = {v: run for (v, s, r), run in runs.items() if s == first and r == 1}
    label = 'HIL, virtual board' if path_name == 'hil' else 'FIL, firmware in simavr'
    fig9 = figures.save(figures.full_and_zoom_figure(
        shown, f'Attitude tracking, {label} (cf. paper Fig. 9)', '[deg]',
        lambda run, i: run['y'][:, i] * figures.DEG, True), out / 'fig9_attitude.png')
    applied = {v: run['applied'] for v, run in shown.items()}
    fig10 = figures.esc_figure(applied)
    fig10.suptitle(f'Pulses the board applied, /esc_applied, {label} (cf. paper Fig. 10)',
                   fontsize=11)
    fig10 = figures.save(fig10, out / 'fig10_esc_applied.png')
    summary = summarise(metrics, sim)
    doc = {'path': path_name, 'settings': settings, 'summary': summary,
           'episodes': {episode_name(*k): dict(m) for k, m in _flat(metrics)}}
    (out / 'report.json').write_text(json.dumps(doc, indent=2, sort_keys=True, default=float)
                                     + '\n')
    n = len(settings['seeds'])
    md = [f'# {label}: {settings["scenario"]}, {n} held-out noise seed(s) '
          f'{settings["seeds"][0]}..{settings["seeds"][-1]}', '',
          f'Flights through serial_bridge and a pseudo-terminal at 115200 baud '
          f'({settings["board"]}), on the {settings.get("clock", "wall")} clock. Mean ± 95 % '
          'CI (t) over the seeds; J = IAE roll + pitch + yaw (Eq. 38); "sim" is the batch '
          'simulation (bit-identical to the DDS graph) on the same seeds.', '',
          markdown_table(summary, path_name), '',
          f'Machine load at the start: {settings["load_start"]}; at the end: '
          f'{settings["load_end"]}. Attempts per episode (a starved chain is flown again): '
          + ', '.join(f'{v} {summary[v]["attempts"]}' for v in summary) + '. Not flown (every '
          'attempt starved): ' + ('; '.join(settings.get('not_flown', [])) or 'none') + '.',
          '', 'Episodes flown again: ' + ('; '.join(
              f'{r["variant"]} seed {r.get("seed")} attempt {r["attempt"]}: {r["why"]}'
              for r in settings.get('rejected', [])) or 'none') + '. Accepted episodes marked: '
          + ('; '.join(f'{v} seed {r["seed"]}: {r["mark"]}' for v, rows in metrics.items()
                       for r in rows if r.get('mark')) or 'none') + '.', '',
          '## Latency per hop (wall clock, all episodes)', '',
          '| hop | p50 [ms] | p99 [ms] | n |', '|---|---|---|---|']
    md += [f'| {k} | {v["p50"]:.2f} | {v["p99"]:.2f} | {v["n"]} |'
           for k, v in settings.get('latency_ms', {}).items()]
    md += ['', '## Figures', '', f'![Fig. 9]({Path(fig9).name})', '',
           f'![Fig. 10]({Path(fig10).name})', '', '## Settings', '', '```json',
           json.dumps(settings, indent=2, default=str), '```']
    (out / 'report.md').write_text('\n'.join(md) + '\n')
    return summary


def _flat(metrics):
    for variant, rows in metrics.items():
        for row in rows:
            yield (variant, row['seed'], row.get('repeat', 1)), row


def private_domain():
    """Return a ROS domain in 60..99 no test session or other run holds (ros_domain's locks)."""
    from quad_attitude_control.ros_domain import private_domain as held
    return held(60, 40)


def parse_args(argv):
    """Parse the runner's options."""
    parser = argparse.ArgumentParser(prog='python -m quad_experiments.hil',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--path', choices=sorted(BOARDS), default='hil')
    parser.add_argument('--scenario', default='pulse')
    parser.add_argument('--variants', default=','.join(report.ALL_VARIANTS))
    parser.add_argument('--seeds', type=int, default=3,
                        help='held-out noise seeds from 1000 (each seed: 30 s per variant)')
    parser.add_argument('--duration', type=float, default=None,
                        help='fly only the first S seconds of the scenario (a short check)')
    parser.add_argument('--realtime', action='store_true',
                        help='fil: pace the firmware to the wall clock (default: simulated time)')
    parser.add_argument('--link-delay', type=float, default=None, metavar='S',
                        help='fil: simulated time from a telemetry frame to its command '
                        '(fil_board --link-delay, default 0.004)')
    parser.add_argument('--repeat', type=int, default=1, metavar='N',
                        help='fly each variant N times in a row on each board (episodes '
                        '<variant>_s<seed>_r<n>): what one episode leaves to the next')
    parser.add_argument('--no-sim', action='store_true', help='skip the batch simulation column')
    parser.add_argument('--controller-param', action='append', default=[], metavar='NAME:=VALUE',
                        help='a controller parameter for every flight (repeatable), e.g. '
                        'watchdog_s:=0.05')
    parser.add_argument('--plant-params', type=Path, default=None,
                        help='default: config/plant_sim.yaml')
    parser.add_argument('--out', type=Path, default=None, help='default: results/<path>')
    args = parser.parse_args(argv)
    args.variants = [v for v in args.variants.split(',') if v]
    unknown = [v for v in args.variants if v not in report.ALL_VARIANTS]
    if unknown or not args.variants:
        parser.error(f'--variants takes some of {", ".join(report.ALL_VARIANTS)}.')
    if args.seeds < 1:
        parser.error('--seeds must be at least 1.')
    if args.repeat < 1:
        parser.error('--repeat must be at least 1.')
    return args


def _fly_seed(args, flight, stand, scenario, seed, sim_time, runs, metrics, failed):
    """Fly every variant on the board of one seed; add to runs, metrics and failed."""
    from quad_experiments.demo_run import wait_for_graph
    wait_for_graph(flight.session, stand.procs)
    # The session asks once whether the plant has a pause service (a stand has none) and waits
    # 1 s for it without spinning: the reliable topics this process reads then hold the bridge
    # and the controller back (FIL: a 2 s stall, the bridge's telemetry timeout, if it fell in
    # an armed flight). Asked here, unarmed.
    flight.session.pause(True)
    for variant, rep in [(v, i) for v in args.variants for i in range(1, args.repeat + 1)]:
        t = time.monotonic()
        try:
            run_, m, attempts = flight.fly(
                stand, scenario, variant,
                timeout_s=scenario.duration_s * (20.0 if sim_time else 1.0) + 60.0)
        except RuntimeError as exc:     # starved in every attempt: say so, go on
            _tag(flight.rejected, seed)
            stand.procs.check_alive()
            failed.append(f'{episode_name(variant, seed, rep)}: {exc}')
            sys.stderr.write(f'[{args.path} seed {seed}] {variant}: {exc}\n')
            continue
        _tag(flight.rejected, seed)
        m.update(stand.speed())
        m.update(seed=seed, attempts=attempts, repeat=rep)
        runs[(variant, seed, rep)], _ = run_, metrics[variant].append(m)
        label = variant if args.repeat == 1 else f'{variant} #{rep}'
        sys.stderr.write(f'[{args.path} seed {seed}] {label:<24} J = {m["J"]:7.2f} deg s, '
                         f'{100 * m["coverage"]:.1f} % of samples, {attempts} attempt(s), '
                         f'{time.monotonic() - t:.0f} s wall\n')
    stand.procs.check_alive()


def _tag(rejected, seed):
    for entry in rejected:
        entry.setdefault('seed', seed)


def load():
    """Return the machine's load averages as `uptime` prints them."""
    return subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()


def run(argv=None):
    """Fly every variant on every seed through the chosen path; return the exit status."""
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.executors import SingleThreadedExecutor
    args = parse_args(sys.argv[1:] if argv is None else argv)
    out = args.out or results_dir() / args.path
    out.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario(args.scenario)
    if args.duration:
        scenario = dataclasses.replace(scenario, duration_s=min(args.duration,
                                                                scenario.duration_s))
    plant_file = args.plant_params or config_dir() / 'plant_sim.yaml'
    seeds = list(range(DEMO_SEED, DEMO_SEED + args.seeds))
    if 'ROS_DOMAIN_ID' not in os.environ:
        os.environ['ROS_DOMAIN_ID'] = private_domain()
    loopback_transport()
    settings = {'path': args.path, 'board': BOARDS[args.path], 'scenario': args.scenario,
                'link_delay_s': args.link_delay,
                'duration_s': scenario.duration_s, 'seeds': seeds, 'repeat': args.repeat,
                'plant_params': str(plant_file), 'variants': args.variants,
                'load_start': load(), 'versions': versions(), 'machine': platform.platform()}
    started = time.monotonic()
    runs, metrics, failed = {}, {v: [] for v in args.variants}, []
    sim_time = args.path == 'fil' and not args.realtime
    settings['clock'] = 'simulated (/clock of fil_board)' if sim_time else 'wall (real time)'
    rclpy.init()
    hops, rejected = {}, []
    try:
        for seed in seeds:
            # One runner node per board: a new FIL board's simulated time starts at 0 again,
            # and a session that saw the last board's samples took the new ones for stale.
            node = rclpy.create_node(f'{args.path}_runner_s{seed}', parameter_overrides=[
                Parameter('use_sim_time', value=sim_time)])
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            flight = Flight(node, executor)
            stand = Stand(args.path, out, plant_file, scenario, seed, sim_time,
                          args.controller_param, [] if args.link_delay is None else
                          ['--link-delay', str(args.link_delay)])
            try:
                _fly_seed(args, flight, stand, scenario, seed, sim_time, runs, metrics, failed)
            finally:
                stand.stop()
                for k, v in flight.hops.items():
                    hops.setdefault(k, []).extend(v)
                rejected += flight.rejected
                executor.shutdown()
                node.destroy_node()
    except (RuntimeError, FileNotFoundError, ValueError) as exc:
        print(f'{args.path} failed: {exc}', file=sys.stderr)
        return 1
    finally:
        rclpy.try_shutdown()
    settings['load_end'] = load()
    settings['not_flown'] = failed
    settings['rejected'] = rejected
    metrics = {v: rows for v, rows in metrics.items() if rows}
    if not metrics:
        print(f'{args.path} failed: no episode completed: {failed}', file=sys.stderr)
        return 1
    settings['latency_ms'] = {k: {'p50': float(np.percentile(v, 50)),
                                  'p99': float(np.percentile(v, 99)), 'n': len(v)}
                              for k, v in hops.items() if v}
    settings['wall_s'] = time.monotonic() - started
    sim = None if args.no_sim else sim_costs(scenario if args.duration else args.scenario,
                                             list(metrics), seeds, plant_file)
    summary = write_outputs(out, args.path, runs, metrics, sim, settings)
    print(markdown_table(summary, args.path))
    print(f'\nWrote {out}/report.md, report.json, fig9_attitude.png, fig10_esc_applied.png and '
          f'bags/ in {settings["wall_s"]:.0f} s.')
    return 0


if __name__ == '__main__':
    sys.exit(run())
