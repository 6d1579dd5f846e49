"""Serial link figures: codec time per 50 Hz cycle and the fraction of 115200 baud used.

serial_codec_us: median time [us] to encode + decode one telemetry and one command frame
(Python codec, quad_serial_bridge.protocol: encode both, feed the bytes to a Parser, decode
both frames), over `--repeats` blocks of 1000 cycles.
serial_codec_vs_reference: the same median divided by the median of a fixed pure-Python
reference workload timed in interleaved blocks of the same run, so a loaded (shared) machine
can be compared across runs: the ratio moves much less than the absolute time.
serial_link_utilisation: telemetry + command frame bytes at 50 Hz, 10 bits a byte (8N1), as a
fraction of one direction's 115200 baud (both directions summed: the conservative figure).
bridge_stop_after_telemetry_loss_ms: the real graph (virtual_arduino on a pty, serial_bridge,
test/pd_controller.py holding the stand near hover, each its own process on a private ROS
domain) with two busy processes (`while True: pass`) on the two cores: armed, the board drops
its telemetry (fault `drop 25`, it still takes commands); the figure is the p99 over the losses
of the time from the last telemetry frame the board sent whole to the board's stop pulse (the
bridge's disarm command as the board read it; both stamps on the board's timeline, its event
log). A stop by the board's own watchdog instead counts as a failure (the bridge missed it).
bridge_command_period_p99_ms / _max_ms: armed, the time between the bridge's command frames
(its /diagnostics command_period_ms_*, the last 500 frames), same run: 20 ms at 50 Hz.
serial_cut_frame_next_loss: the framing's one known loss (docs/serial_protocol.md): of frames
cut one byte early and followed by whole frames, the fraction that cost the next frame (1/256
expected: the cut frame's CRC high byte is the next sync byte 0xA5); `wrong` counts frames
accepted with content that was never sent (0 expected).
motor_test_stop_after_telemetry_loss_ms: the same graph without a controller (the motor test
needs none): `~/motor_test` spins motor 1 at 1200 us and, 0.2 s into the spin, the board drops
its telemetry (`drop 25`); the p99 over the losses of the time from the last telemetry frame
the board sent whole to the board's stop pulse (the bridge's stop command as the board read
it); a stop by the board's own watchdog counts as a failure. Two busy processes beside it; the
stand is put back level (`~/reset`, SIM_RESET) between losses.
The _sched_fifo figures: the same with the bridge on SCHED_FIFO 10 (QUAD_RT_PRIORITY=10; skipped
where not permitted); the _no_busy figures: normal scheduling without the two busy processes
(the machine's other load, recorded as load_1min, stays).
"""
import argparse
import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

from quad_attitude_control.ros_domain import loopback_transport
from quad_serial_bridge import protocol as P


def _reference(n=200):
    """Fixed interpreter workload (~ the same mix as the codec: calls, tuples, int ops)."""
    acc = 0
    for i in range(n):
        t = (i, i + 1, i ^ 0x5A)
        acc = (acc + t[2] * 3) & 0xFFFF
    return acc


def codec_cycle_us(repeats=31, block=1000):
    """Return (codec per-cycle times [us], reference per-call times [us]), interleaved blocks."""
    tel = P.Telemetry(123456, 0.26, -0.12, 3.1, 1.5, -0.25, 0.01, 3, 7, (1350, 1420, 1380, 1401))
    cmd = P.Command((1234.0, 1500.0, 1777.0, 2000.0), True)
    parser = P.Parser()
    encode, decode, feed = P.encode, P.decode, parser.feed
    times, ref = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(block):
            for frame in feed(encode(tel, i) + encode(cmd, i)):
                decode(frame)
        times.append((time.perf_counter() - t0) / block * 1e6)
        t0 = time.perf_counter()
        for _ in range(block):
            _reference()
        ref.append((time.perf_counter() - t0) / block * 1e6)
    if parser.frames_ok != 2 * repeats * block or parser.crc_errors:
        raise RuntimeError('the codec benchmark lost frames: the parser is broken.')
    return times, ref


ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'


class _Graph:
    """virtual_arduino + serial_bridge + the PD controller on a private domain, and a probe."""

    def __init__(self, tmp, domain, rt_priority=0, controller=True, bridge_params=()):
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        loopback_transport(self.env, force=True)
        self.env.pop('QUAD_RT_PRIORITY', None)
        os.environ.update(ROS_DOMAIN_ID=str(domain))
        loopback_transport(force=True)
        self.link, self.control = f'{tmp}/stand', f'{tmp}/control'
        self.events = Path(tmp) / 'events.jsonl'
        self.procs = []
        self._start(sys.executable, '-m', 'quad_serial_bridge.virtual_arduino', '--link',
                    self.link, '--control', self.control, '--events', str(self.events))
        deadline = time.monotonic() + 30.0
        while not os.path.exists(self.link) and time.monotonic() < deadline:
            time.sleep(0.05)
        bridge = INSTALL / 'quad_serial_bridge' / 'lib' / 'quad_serial_bridge' / 'serial_bridge'
        env = dict(self.env, QUAD_RT_PRIORITY=str(rt_priority)) if rt_priority else None
        params = [a for p in bridge_params for a in ('-p', p)]
        self._start(str(bridge), '--ros-args', '-p', f'port:={self.link}', *params, env=env)
        if controller:
            self._start(sys.executable, str(ROOT / 'test' / 'pd_controller.py'))
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from std_srvs.srv import SetBool, Trigger
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('bench_serial_probe', context=self.context)
        from rclpy.executors import SingleThreadedExecutor
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.SetBool, self.diag = SetBool, []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, 10)
        self.arm_cli = self.node.create_client(SetBool, '/serial_bridge/arm')
        self.Trigger = Trigger
        self.test_cli = self.node.create_client(Trigger, '/serial_bridge/motor_test')
        self.reset_cli = self.node.create_client(Trigger, '/serial_bridge/reset')

    def _start(self, *argv, env=None):
        self.procs.append(subprocess.Popen(argv, env=env or self.env, stdout=subprocess.DEVNULL,
                                           stderr=subprocess.DEVNULL, start_new_session=True))

    def spin(self, seconds, until=None):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not (until and until()):
            self.executor.spin_once(timeout_sec=0.01)

    def arm(self, tries=30):
        """Arm; retry refusals for a moment (a starved process makes a link stale briefly)."""
        if not self.arm_cli.wait_for_service(timeout_sec=30.0):
            raise RuntimeError('serial_bridge offers no ~/arm: is it built (make build)?')
        for _ in range(tries):
            future = self.arm_cli.call_async(self.SetBool.Request(data=True))
            self.spin(5.0, future.done)
            if future.done() and future.result().success:
                return
            self.spin(0.3)
        raise RuntimeError(f'the bridge refused to arm: {future.result().message}')

    def diagnostics(self):
        n = len(self.diag)
        self.spin(3.0, lambda: any(s.name == 'serial_bridge: link'
                                   for m in self.diag[n:] for s in m.status))
        for m in reversed(self.diag):
            for s in m.status:
                if s.name == 'serial_bridge: link':
                    return {kv.key: kv.value for kv in s.values}
        raise RuntimeError('no /diagnostics from serial_bridge')

    def trigger(self, client):
        """Call a Trigger service; return its future."""
        if not client.wait_for_service(timeout_sec=30.0):
            raise RuntimeError('serial_bridge offers no set-up services: is it built?')
        return client.call_async(self.Trigger.Request())

    def read_events(self):
        return [json.loads(x) for x in self.events.read_text().splitlines() if x.strip()]

    def fault(self, line):
        t = time.monotonic()
        with open(self.control, 'w') as fifo:
            fifo.write(line + '\n')
        return t

    def stop(self):
        self.node.destroy_node()
        import rclpy
        rclpy.shutdown(context=self.context)
        from benchlib import stop_process_groups
        stop_process_groups(self.procs)


def _stop_latency_ms(graph, t_fault):
    """Return (ms from the last whole telemetry frame to the stop pulse, the stop's cause)."""
    events = [json.loads(x) for x in graph.events.read_text().splitlines() if x.strip()]
    fault = next(e for e in events if e['t'] >= t_fault - 0.5 and e['event'] == 'fault'
                 and e['kind'] == 'drop')
    t_last = fault['last_telemetry_t']
    stop = next((e for e in events if e['t'] > t_last and not e.get('armed', True)
                 and e['event'] in ('outputs', 'watchdog_trip')), None)
    if stop is None:        # nothing to stop: it had disarmed before the loss (spuriously)
        return None, 'disarmed before the loss'
    return (stop['t'] - t_last) * 1e3, stop['event']


def bridge_stop_latency(losses, busy=2, rt_priority=0):
    """Return (stop latencies [ms], their causes, the bridge's diagnostics) of one run."""
    hogs = []
    with tempfile.TemporaryDirectory() as tmp:
        graph = _Graph(tmp, 120 + os.getpid() % 50, rt_priority)
        try:
            graph.spin(3.0)             # the controller and the bridge find each other
            hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
                    for _ in range(busy)]
            latencies, causes = [], []
            for k in range(losses):
                graph.arm()
                graph.spin(1.5)
                t_fault = graph.fault('drop 25')
                graph.spin(0.8)
                ms, cause = _stop_latency_ms(graph, t_fault)
                causes.append(cause)
                if ms is None:
                    print(f'  loss {k + 1}/{losses}: {cause}', flush=True)
                    continue
                latencies.append(ms)
                print(f'  loss {k + 1}/{losses}: stop {ms:.1f} ms after the last good frame '
                      f'({cause}); load {os.getloadavg()[0]:.2f}', flush=True)
            d = graph.diagnostics()
        finally:
            for hog in hogs:
                hog.kill()
                hog.wait()
            graph.stop()
    return latencies, causes, d


def _test_spinning(graph, t0):
    """Return True once the board got a motor-test command above the stop pulse after t0."""
    return any(e['t'] > t0 and e['event'] == 'command' and e['arm'] and max(e['esc_us']) > 1000
               for e in graph.read_events())


def motor_test_stop_latency(losses, busy=2):
    """Return (stop latencies [ms], their causes) of telemetry losses during motor tests."""
    hogs = []
    with tempfile.TemporaryDirectory() as tmp:
        graph = _Graph(tmp, 120 + os.getpid() % 50, controller=False,
                       bridge_params=('motor_test.motors:=[1]', 'motor_test.duration_s:=3.0'))
        try:
            graph.spin(3.0)
            hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
                    for _ in range(busy)]
            latencies, causes = [], []
            for k in range(losses):
                t0 = time.monotonic()
                future = graph.trigger(graph.test_cli)
                graph.spin(20.0, lambda: future.done() or _test_spinning(graph, t0))
                if future.done():
                    causes.append('refused: ' + future.result().message)
                    print(f'  loss {k + 1}/{losses}: {causes[-1]}', flush=True)
                else:
                    graph.spin(0.2)
                    t_fault = graph.fault('drop 25')
                    graph.spin(20.0, future.done)
                    graph.spin(3.0, lambda: any(     # a loaded board reads the FIFO late
                        e['event'] == 'fault' and e['t'] >= t_fault - 0.5
                        for e in graph.read_events()))
                    ms, cause = _stop_latency_ms(graph, t_fault)
                    causes.append(cause)
                    if ms is not None:
                        latencies.append(ms)
                    print(f'  loss {k + 1}/{losses}: stop '
                          + (f'{ms:.1f} ms after the last good frame' if ms is not None
                             else 'not seen') + f' ({cause}); load {os.getloadavg()[0]:.2f}',
                          flush=True)
                graph.spin(0.8)
                reset = graph.trigger(graph.reset_cli)      # the stand back level
                graph.spin(5.0, reset.done)
                graph.spin(0.5)
        finally:
            for hog in hogs:
                hog.kill()
                hog.wait()
            graph.stop()
    return latencies, causes


def _motor_test_figure(latencies, causes, meter):
    import numpy as np
    missed = sum(c == 'watchdog_trip' for c in causes)
    failed = len(causes) - len(latencies)
    print(f'  motor test: {len(latencies)} stops measured, {missed} by the board\'s watchdog, '
          f'{failed} not measured', flush=True)
    return {'motor_test_stop_after_telemetry_loss_ms': {
        'value': float(np.percentile(latencies, 99)) if latencies else float('nan'),
        'unit': 'ms', 'target': '<= 100', 'runs': len(latencies),
        'max': round(max(latencies), 2) if latencies else None,
        'median': round(float(np.median(latencies)), 2) if latencies else None,
        'stopped_by_board_watchdog': missed, 'not_measured': failed,
        'load_1min': round(os.getloadavg()[0], 2), 'steal_pct': meter.rounded()}}


def _rt_refused(priority):
    code = ('from quad_attitude_control.spinning import set_realtime_priority; '
            f'print(set_realtime_priority({priority}) or "")')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    return out.stdout.strip() or None


def _stop_figures(suffix, latencies, causes, d, meter):
    import numpy as np
    bridge_missed = sum(c == 'watchdog_trip' for c in causes)
    spurious = sum(c == 'disarmed before the loss' for c in causes)
    lat = float(np.percentile(latencies, 99))
    figs = {
        'bridge_stop_after_telemetry_loss_ms' + suffix: {
            'value': lat, 'unit': 'ms', 'target': '<= 100' if not suffix else 'informative',
            'runs': len(latencies), 'max': round(max(latencies), 2),
            'median': round(float(np.median(latencies)), 2),
            'stopped_by_board_watchdog': bridge_missed,
            'disarmed_before_the_loss': spurious},
        'bridge_command_period_p99_ms' + suffix: {
            'value': float(d['command_period_ms_p99']), 'unit': 'ms',
            'target': '<= 25' if not suffix else 'informative', 'runs': 1},
        'bridge_command_period_max_ms' + suffix: {
            'value': float(d['command_period_ms_max']), 'unit': 'ms', 'target': 'informative',
            'runs': 1, 'tick_late_ms_p99': d['tick_late_ms_p99'],
            'gc_pause_ms_max': d['gc_pause_ms_max'], 'write_ms_max': d['write_ms_max'],
            'command_resends': d['command_resends']},
    }
    for f in figs.values():
        f['load_1min'] = round(os.getloadavg()[0], 2)
        f['steal_pct'] = meter.rounded()
    if bridge_missed:
        print(f'  WARNING: {bridge_missed} losses were stopped by the board\'s watchdog, not by '
              'the bridge', flush=True)
    return figs


def main():
    """Measure, print and write the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--out', help='JSON output path')
    ap.add_argument('--repeats', type=int, default=31)
    ap.add_argument('--quick', action='store_true', help='11 blocks instead of --repeats')
    args = ap.parse_args()
    times, ref = codec_cycle_us(11 if args.quick else args.repeats)
    codec = statistics.median(times)
    figures = {
        'serial_codec_us': {'value': codec, 'unit': 'us', 'target': '<= 20',
                            'runs': len(times)},
        'serial_codec_vs_reference': {'value': codec / statistics.median(ref), 'unit': 'ratio',
                                      'target': 'informative', 'runs': len(times)},
        'serial_link_utilisation': {'value': P.link_utilisation(50.0), 'unit': 'fraction',
                                    'target': '< 0.30', 'runs': 1},
    }
    from quad_serial_bridge.framing_loss import cut_frame_loss
    trials = 50_000 if args.quick else 1_000_000
    lost, wrong = cut_frame_loss(trials, cut=1)
    figures['serial_cut_frame_next_loss'] = {
        'value': lost / trials, 'unit': 'fraction', 'target': 'informative (1/256 = 0.0039)',
        'runs': trials, 'lost': lost, 'wrong': wrong}
    print(f'frames cut one byte early: {lost} of {trials} cost the next frame '
          f'({100.0 * lost / trials:.3f} %), {wrong} wrong frames accepted')
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from benchlib import StealMeter
    rt = 0 if _rt_refused(10) else 10
    for suffix, busy, prio, losses in (('', 2, 0, 8 if args.quick else 30),
                                       ('_sched_fifo', 2, rt, 4 if args.quick else 10),
                                       ('_no_busy', 0, 0, 4 if args.quick else 10)):
        if suffix == '_sched_fifo' and not prio:
            print('bridge with SCHED_FIFO: not permitted here (CAP_SYS_NICE), skipped')
            continue
        print(f'bridge stop after telemetry loss, {busy} busy processes, {losses} losses, '
              + (f'bridge on SCHED_FIFO {prio}:' if prio else 'normal scheduling:'))
        with StealMeter() as meter:
            latencies, causes, d = bridge_stop_latency(losses, busy, prio)
        figures.update(_stop_figures(suffix, latencies, causes, d, meter))
        print(f'  {meter.label()}; tick late p99 {d["tick_late_ms_p99"]} ms, max '
              f'{d["tick_late_ms_max"]} ms; gc pause max {d["gc_pause_ms_max"]} ms; write max '
              f'{d["write_ms_max"]} ms; resends {d["command_resends"]}')
    losses = 8 if args.quick else 30
    print(f'motor test stop after telemetry loss, 2 busy processes, {losses} losses:')
    with StealMeter() as meter:
        latencies, causes = motor_test_stop_latency(losses)
    figures.update(_motor_test_figure(latencies, causes, meter))
    for name, f in figures.items():
        print(f"{name:44s} {f['value']:10.4f} {f['unit']:9s} target {f['target']}")
    print(f'(codec blocks min {min(times):.2f} / max {max(times):.2f} us; reference median '
          f'{statistics.median(ref):.2f} us; load average {os.getloadavg()[0]:.2f})')
    if args.out:
        with open(args.out, 'w') as fh:
            json.dump(figures, fh, indent=1)


if __name__ == '__main__':
    main()
