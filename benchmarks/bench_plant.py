"""
Benchmark of the stand model and the simulated graph (DESIGN §10), from real processes.

`python benchmarks/bench_plant.py --out F.json [--quick]` prints and writes
{figure: {value, unit, target, runs}}:
- plant_candidate_steps_per_s: batch 900, 20 RK4 sub-steps per control step, 2 numba threads.
- lockstep_real_time_factor: plant_sim (lockstep) + attitude_controller (config/controller/
  pid.yaml), simulated seconds per wall second, from the plant's /diagnostics step counter
  (the probe subscribes nothing else, so it adds no load to the loop); the median of 5 runs of
  10 s (1 of 8 s with --quick), normal scheduling. Each run also records the CPU time the
  hypervisor stole from this VM meanwhile (steal_pct, /proc/stat): the figure follows it.
- lockstep_real_time_factor_pd: the same with test/pd_controller.py (plain rclpy messages, no
  raw CDR) instead.
- graph_latency_p99_ms: realtime, /attitude stamp -> /esc_command received by a probe
  process [ms], 60 s (10 s with --quick), plant_sim and the controller on SCHED_FIFO 10
  (QUAD_RT_PRIORITY, as `sim_graph --rt-priority 10`), the probe on SCHED_FIFO 5, so batch
  jobs on the shared machine do not queue the loop. Where SCHED_FIFO is not permitted the
  figure is measured with normal scheduling and the printout says so.
- loop_jitter_p99_ms: the same run, |period - 20 ms| of the /attitude stamps (the loop clock).
- graph_latency_p99_ms_normal_sched, loop_jitter_p99_ms_normal_sched: the same with normal
  (CFS) scheduling of every process: these follow the machine's load.
Each graph runs on its own ROS domain (localhost only); every process is stopped at the end.
The machine is shared: every figure carries the 1-minute load average at its start
(load_1min), and the printout shows it.
"""
import os
import subprocess
import sys
import time
from pathlib import Path

from benchlib import emit, figure, parse_args, StealMeter, stop_process_groups
import numpy as np
from quad_attitude_control.ros_domain import loopback_transport
from quad_plant_sim import model

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'
PLANT = [str(INSTALL / 'quad_plant_sim' / 'lib' / 'quad_plant_sim' / 'plant_sim'),
         '--ros-args', '--params-file', str(ROOT / 'config' / 'plant_sim.yaml')]
CONTROLLER = [str(INSTALL / 'quad_attitude_control' / 'lib' / 'quad_attitude_control' /
                  'controller'), '--ros-args', '--params-file',
              str(ROOT / 'config' / 'controller' / 'pid.yaml')]
PD = [sys.executable, str(ROOT / 'test' / 'pd_controller.py'), '--ros-args']
SIM = ['-p', 'use_sim_time:=true']


def plant_steps_per_s(n=900, steps=500, block=150, runs=3):
    """Return (best, all) candidate control steps per second over 2 numba threads."""
    pp = model.pack_plant({}, n)
    esc = np.full((n, 4), float(model.hover_esc_us(pp)[0])) + np.linspace(0, 40, n)[:, None]
    dist = np.zeros((n, 3))
    x = model.initial_state(pp, np.zeros((n, 3)))
    model.plant_advance_parallel(pp, x, esc, dist, 20, 1e-3, block)
    rates = []
    for _ in range(runs):
        x = model.initial_state(pp, np.zeros((n, 3)))
        t0 = time.perf_counter()
        for _ in range(steps):
            model.plant_advance_parallel(pp, x, esc, dist, 20, 1e-3, block)
        rates.append(n * steps / (time.perf_counter() - t0))
    return max(rates), rates


class Graph:
    """Node processes on a private ROS domain, stopped together (process groups)."""

    def __init__(self, domain, rt_priority=0):
        """Remember the environment every process of this graph gets (QUAD_RT_PRIORITY)."""
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        loopback_transport(self.env, force=True)
        self.env.pop('QUAD_RT_PRIORITY', None)
        if rt_priority:
            self.env['QUAD_RT_PRIORITY'] = str(rt_priority)
        self.procs = []

    def start(self, argv):
        """Start one process (output discarded)."""
        self.procs.append(subprocess.Popen(argv, env=self.env, stdout=subprocess.DEVNULL,
                                           stderr=subprocess.DEVNULL, start_new_session=True))

    def stop(self):
        """SIGINT every process group, SIGKILL what is left after 5 s."""
        stop_process_groups(self.procs)
        self.procs = []


_PROBE = r'''
import json, sys, time
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import Imu, JointState
from quad_attitude_control.spinning import set_realtime_priority
from quad_attitude_control.wire import read_stamp
what, seconds, warmup = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
priority = int(sys.argv[4])
rclpy.init()
node = rclpy.create_node('bench_probe')
steps, lat, stamps = [], [], []
def on_diag(m):
    for s in m.status:
        if s.name == 'plant_sim':
            steps.append((time.monotonic(), int({kv.key: kv.value for kv in s.values}['steps'])))
def on_esc(data):            # raw CDR: the receive instant is not delayed by a conversion
    now = time.time_ns()
    sec, nanosec = read_stamp(data)
    if sec or nanosec:
        lat.append(now - (sec * 1_000_000_000 + nanosec))
def on_att(data):
    sec, nanosec = read_stamp(data)
    stamps.append(sec * 1_000_000_000 + nanosec)
if what == 'rtf':
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
else:
    node.create_subscription(JointState, '/esc_command', on_esc,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE),
                             raw=True)
    deep = QoSProfile(depth=100, reliability=qos_profile_sensor_data.reliability)
    node.create_subscription(Imu, '/attitude', on_att, deep, raw=True)
ex = EventsExecutor()
ex.add_node(node)
reason = set_realtime_priority(priority) if priority else None
if reason:
    print(reason, file=sys.stderr)
# Warm-up: until the loop runs (a cold numba cache costs the controller 10+ s), then warmup s.
t0 = time.monotonic()
running = lambda: (steps and steps[-1][1] > 0) if what == 'rtf' else len(lat) > 0
while not running() and time.monotonic() - t0 < 180.0:
    ex.spin_once(timeout_sec=0.05)
t0 = time.monotonic()
while time.monotonic() - t0 < warmup:
    ex.spin_once(timeout_sec=0.05)
steps.clear(); lat.clear(); stamps.clear()
t0 = time.monotonic()
while time.monotonic() - t0 < seconds:
    ex.spin_once(timeout_sec=0.05)
print(json.dumps({'steps': steps, 'lat': lat, 'stamps': stamps}))
'''


def _probe(graph, what, seconds, warmup, priority=0):
    import json
    out = subprocess.run([sys.executable, '-c', _PROBE, what, str(seconds), str(warmup),
                          str(priority)],
                         env=graph.env, capture_output=True, text=True,
                         timeout=seconds + warmup + 240)
    if out.returncode != 0:
        raise RuntimeError(f'the probe failed: {out.stderr.strip().splitlines()[-1:]}')
    return json.loads(out.stdout.strip().splitlines()[-1])


def lockstep_real_time_factor(controller, seconds, domain):
    """Return simulated s per wall s of plant_sim (lockstep) + `controller` (argv)."""
    graph = Graph(domain)
    try:
        graph.start(PLANT + ['-p', 'mode:=lockstep'])
        graph.start(controller + SIM)
        data = _probe(graph, 'rtf', seconds, warmup=2.0)
    finally:
        graph.stop()
    steps = [s for s in data['steps'] if s[1] > 0]
    if len(steps) < 2:
        raise RuntimeError('lockstep did not advance: no plant_sim step counts on /diagnostics')
    (w0, s0), (w1, s1) = steps[0], steps[-1]
    return (s1 - s0) / 50.0 / (w1 - w0)


def realtime_latency_jitter(seconds, domain, rt_priority=0):
    """Return (latency p99 [ms], jitter p99 [ms], samples) of the realtime graph."""
    graph = Graph(domain, rt_priority)
    try:
        graph.start(PLANT + ['-p', 'mode:=realtime'])
        graph.start(CONTROLLER)
        data = _probe(graph, 'latency', seconds, warmup=2.0,
                      priority=max(1, rt_priority // 2) if rt_priority else 0)
    finally:
        graph.stop()
    lat = np.array(data['lat']) / 1e6
    stamps = np.unique(np.array(data['stamps'], dtype=np.int64))
    periods = np.diff(stamps) / 1e6
    periods = periods[periods < 30.0]        # a sample the probe missed is not loop jitter
    if lat.size < 10 or periods.size < 10:
        raise RuntimeError('the realtime graph produced no data')
    return (float(np.percentile(lat, 99)), float(np.percentile(np.abs(periods - 20.0), 99)),
            int(lat.size))


def _loaded(fig, load):
    fig['load_1min'] = round(load, 2)
    return fig


def _rt_permitted(priority):
    # Ask in a child process, so this one keeps its own scheduling.
    code = ('import sys; from quad_attitude_control.spinning import set_realtime_priority; '
            f'r = set_realtime_priority({priority}); print(r or "")')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    return out.stdout.strip() or None


def main():
    """Run the benchmarks, print and write the figures."""
    args = parse_args(__doc__.split('\n')[1])
    domain = 150 + os.getpid() % 50
    figs = {}
    load = os.getloadavg()[0]
    best, rates = plant_steps_per_s(runs=3 if args.quick else 5)
    print(f'plant_candidate_steps_per_s runs: {", ".join(f"{r:.3g}" for r in rates)} '
          f'(load {load:.2f})')
    figs['plant_candidate_steps_per_s'] = _loaded(
        figure(best, 'steps/s', '>= 5e6', len(rates)), load)
    rtf_s, rtf_runs = (8.0, 1) if args.quick else (10.0, 5)
    for name, argv in (('lockstep_real_time_factor', CONTROLLER),
                       ('lockstep_real_time_factor_pd', PD)):
        load = os.getloadavg()[0]
        runs, meters = [], []
        for _ in range(rtf_runs):
            with StealMeter() as meter:
                runs.append(lockstep_real_time_factor(argv, rtf_s, domain))
            meters.append(meter)
        print(f'{name} runs: ' + ', '.join(f'{r:.1f} ({m.label()})' for r, m in zip(runs, meters))
              + f' (load {load:.2f})')
        fig = _loaded(figure(float(np.median(runs)), 'x', '>= 50', len(runs)), load)
        fig['runs_values'] = [round(r, 1) for r in runs]
        fig['steal_pct'] = [m.rounded() for m in meters]
        figs[name] = fig
    rt_s = 10.0 if args.quick else 60.0
    priority = 10
    refused = _rt_permitted(priority)
    if refused:
        print(f'graph_latency/loop_jitter: {refused} Measured with normal scheduling.')
    for suffix, prio in (('', 0 if refused else priority), ('_normal_sched', 0)):
        load = os.getloadavg()[0]
        with StealMeter() as meter:
            lat, jitter, n = realtime_latency_jitter(rt_s, domain, prio)
        label = f'SCHED_FIFO {prio}' if prio else 'normal scheduling'
        print(f'realtime ({label}): {n} commands, latency p99 {lat:.3f} ms, '
              f'jitter p99 {jitter:.3f} ms (load {load:.2f}; {meter.label()})')
        for fig_name, value, target in (('graph_latency_p99_ms', lat, '<= 3'),
                                        ('loop_jitter_p99_ms', jitter, '<= 1')):
            fig = _loaded(figure(value, 'ms', target, 1), load)
            fig['steal_pct'] = meter.rounded()
            figs[fig_name + suffix] = fig
    print(f'load average (1 min) {os.getloadavg()[0]:.2f} at the end (2 cores)')
    emit(figs, args.out)


if __name__ == '__main__':
    main()
