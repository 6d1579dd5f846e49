"""
Controller safety figures: its own stop after the attitude source dies, its answers under a flood.

    python benchmarks/bench_controller_safety.py --out results/bench_controller_safety.json

controller_stop_after_attitude_loss_ms: the controller (its declared defaults) and the real-time
plant_sim, each its own process on a private ROS domain (test/conftest.py's domain lock), with
two busy processes (`while True: pass`) on the two cores, as bridge_stop_after_telemetry_loss_ms:
plant_sim is killed with SIGKILL after 1 s of flight and started again, `--trials` times; the
figure is the p99 over the kills of the time from the last /attitude sample (its stamp: the
plant's system clock at publishing) to the controller's stop command (the DDS source timestamp
of the first zero-stamped /esc_command sent after that sample), both on this machine's one clock
(test/controller_timing.py). A kill with no stop within 1.5 s counts as a failure (`missed`).
_no_busy: the same without the busy processes (the machine's other load stays, see load_1min).
setpoint_flood_esc_silence_ms: while another process publishes 20 000 far-future setpoints
(test/setpoint_flood.py) and the probe feeds a 50 Hz /attitude for 8 s, the longest time
/esc_command stayed silent while a sample waited for its answer (controller_timing.
longest_silence_ms); its p99 answer latency and the samples never answered beside it. Issue 23
measured a 223 ms stall before the setpoint queue was bounded and its setpoints read from their
CDR bytes.
"""
import argparse
import json
import os
from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import conftest  # noqa: E402  (picks and locks a free ROS domain on import)
from benchlib import StealMeter  # noqa: E402
from controller_timing import (answer_latencies, AttitudeLossTrials, load,  # noqa: E402
                               longest_silence_ms, percentiles)


class _Probe:
    """A probe node in this process (as conftest's rclpy_node) and the processes started."""

    def __init__(self, tmp):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.tmp, self.procs = Path(tmp), []
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(f'bench_safety_probe_{os.getpid()}', context=self.context)
        self.node.executor_for_test = SingleThreadedExecutor(context=self.context)
        self.node.executor_for_test.add_node(self.node)

    def start(self, argv):
        log = self.tmp / f'proc.{len(self.procs)}.log'
        proc = conftest.NodeProcess(argv, log_path=log)
        self.procs.append(proc)
        return proc

    def spin(self, predicate, timeout):
        return conftest.spin_until(self.node, predicate, timeout)

    def close(self):
        import rclpy
        for proc in reversed(self.procs):
            proc.stop()
        self.node.executor_for_test.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def _controller(probe):
    probe.start([conftest.executable('quad_attitude_control', 'controller'), '--ros-args',
                 '-p', "gains_search_path:=''"])


def stop_latencies(tmp, trials, busy):
    """Return (latencies [ms], missed) of `trials` plant kills beside `busy` busy processes."""
    probe = _Probe(tmp)
    hogs = []
    try:
        _controller(probe)
        plant_argv = [conftest.executable('quad_plant_sim', 'plant_sim'), '--ros-args',
                      '--params-file', str(ROOT / 'config' / 'plant_sim.yaml'),
                      '-p', 'mode:=realtime']
        loss = AttitudeLossTrials(probe.node, probe.spin, lambda: probe.start(plant_argv).proc)
        hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
                for _ in range(busy)]
        latencies, missed = [], 0
        for k in range(trials):
            ms = loss.trial()
            if ms is None:
                missed += 1
            else:
                latencies.append(ms)
            print(f'  kill {k + 1}/{trials}: ' + ('no stop within 1.5 s' if ms is None else
                                                  f'stop {ms:.1f} ms after the last /attitude')
                  + f'; load {load()}', flush=True)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
        probe.close()
    return latencies, missed


def flood_latencies(tmp, count=20000, seconds=8.0):
    """Return answer_latencies(...) while `count` setpoints arrive."""
    from test_controller_node import Probe
    probe = _Probe(tmp)
    try:
        _controller(probe)
        p = Probe(probe.node)
        p.wait_ready()
        probe.spin(lambda: probe.node.count_subscribers('attitude_setpoint') > 0, 10.0)
        probe.start([conftest.PYTHON, str(ROOT / 'test' / 'setpoint_flood.py'), '--count',
                     str(count), '--delay', '1.0'])
        return answer_latencies(p, seconds)
    finally:
        probe.close()


def _stop_figure(name, latencies, missed, meter, target):
    p50, p99, worst = percentiles(latencies)
    return {name: {'value': p99, 'unit': 'ms', 'target': target, 'runs': len(latencies),
                   'median': round(p50, 2), 'max': round(worst, 2), 'missed': missed,
                   'load_1min': load(), 'steal_pct': meter.rounded()}}


def main():
    """Measure, print and write the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--out', help='JSON output path')
    ap.add_argument('--trials', type=int, default=30)
    ap.add_argument('--quick', action='store_true', help='8 kills (4 without busy processes)')
    args = ap.parse_args()
    import numpy as np
    import tempfile
    figures = {}
    runs = (('', 2, 8 if args.quick else args.trials, '<= 100'),
            ('_no_busy', 0, 4 if args.quick else 10, 'informative'))
    for suffix, busy, trials, target in runs:
        print(f'controller stop after attitude loss: {trials} kills of plant_sim, {busy} busy '
              'processes', flush=True)
        with tempfile.TemporaryDirectory() as tmp, StealMeter() as meter:
            latencies, missed = stop_latencies(tmp, trials, busy)
        figures.update(_stop_figure('controller_stop_after_attitude_loss_ms' + suffix,
                                    latencies, missed, meter, target))
    print('answers while 20 000 far-future setpoints arrive:', flush=True)
    with tempfile.TemporaryDirectory() as tmp, StealMeter() as meter:
        late, sent, answers = flood_latencies(tmp)
    lat = np.array(list(late.values()))
    figures['setpoint_flood_esc_silence_ms'] = {
        'value': longest_silence_ms(sent, answers), 'unit': 'ms', 'target': '<= 200',
        'runs': len(sent), 'answer_p99_ms': round(float(np.percentile(lat, 99)), 2),
        'unanswered': len(sent) - len(late), 'load_1min': load(), 'steal_pct': meter.rounded()}
    for name, f in figures.items():
        print(f"{name:44s} {f['value']:10.4f} {f['unit']:4s} target {f['target']}")
    if args.out:
        with open(args.out, 'w') as fh:
            json.dump(figures, fh, indent=1)


if __name__ == '__main__':
    main()
