"""
plant_sim in a real graph: real-time rate, lockstep speed and agreement, stall reporting.

The controller is the product's attitude_controller with config/controller/pid.yaml; every node
is a separate process on an isolated domain. The probe reads /attitude as CDR bytes (wire.py),
reliably in lockstep (plant_sim offers a reliable 20000-deep history there: at 50-80x real time
a best-effort reader in a busy test process drops samples) and as sensor data in real time; the
comparison skips grid points that fall in a gap of the recording.
"""
import sys
import time

import pytest
from conftest import ROOT, spin_until
import numpy as np

PID_FILE = str(ROOT / 'config' / 'controller' / 'pid.yaml')
PLANT_FILE = str(ROOT / 'config' / 'plant_sim.yaml')
SIM = ['--ros-args', '-p', 'use_sim_time:=true']


class Recorder:
    """Subscribe /attitude, /attitude_setpoint and /diagnostics of the graph on a probe node."""

    def __init__(self, node):
        """Create the subscriptions."""
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Vector3Stamped
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        sys.path.insert(0, str(ROOT / 'src' / 'quad_attitude_control'))
        from quad_attitude_control import interface, wire
        self.i, self.wire, self.node, self._att_sub = interface, wire, node, None
        self.att, self.setpoints, self.diag, self.sp_arrival = [], [], [], []
        self.subscribe_attitude('realtime')
        node.create_subscription(Vector3Stamped, '/attitude_setpoint', self._sp, QoSProfile(
            depth=100, reliability=ReliabilityPolicy.RELIABLE))
        node.create_subscription(DiagnosticArray, '/diagnostics', self._diag, 10)

    def subscribe_attitude(self, mode):
        """(Re)subscribe /attitude as plant_sim offers it in `mode`, as raw CDR bytes."""
        from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu
        if self._att_sub is not None:
            self.node.destroy_subscription(self._att_sub)
        reliability = (ReliabilityPolicy.RELIABLE if mode == 'lockstep'
                       else qos_profile_sensor_data.reliability)
        self._att_sub = self.node.create_subscription(
            Imu, '/attitude', self._att, QoSProfile(depth=20000, reliability=reliability),
            raw=True)

    def clear(self):
        """Forget everything recorded (the subscriptions stay)."""
        for name in ('att', 'setpoints', 'diag', 'sp_arrival'):
            getattr(self, name).clear()

    def _att(self, data):
        (sec, nanosec), q, _ = self.wire.read_imu(data)
        self.att.append((sec * 1_000_000_000 + nanosec, time.monotonic(),
                         self.i.quaternion_to_euler(*q)))

    def _sp(self, m):
        self.setpoints.append(self.i.stamp_to_ns(m.header.stamp))
        self.sp_arrival.append(time.monotonic())

    def _diag(self, m):
        for s in m.status:
            if s.name == 'plant_sim':
                self.diag.append(dict({kv.key: kv.value for kv in s.values},
                                      message=s.message, level=int.from_bytes(s.level, 'little')
                                      if isinstance(s.level, bytes) else int(s.level)))

    def trajectory(self, duration_s):
        """Return (t [s] since the episode start, att[K, 3] [rad]) over the scenario."""
        start = min(self.setpoints)
        t = np.array([(a[0] - start) / 1e9 for a in self.att])
        att = np.array([a[2] for a in self.att])
        keep = (t >= -0.1) & (t <= duration_s)
        _, idx = np.unique(t[keep], return_index=True)
        return t[keep][idx], att[keep][idx]


def _plant(start_node, mode):
    return start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
                      '-p', f'mode:={mode}', '-p', 'sensor.noise:=false')


def _controller(start_node, mode):
    return start_node('quad_attitude_control', 'controller', '--ros-args', '--params-file',
                      PID_FILE, *(SIM[1:] if mode == 'lockstep' else []))


@pytest.mark.serial
def test_realtime_keeps_50_hz(start_node, rclpy_node):
    rec = Recorder(rclpy_node)
    _plant(start_node, 'realtime')
    _controller(start_node, 'realtime')
    assert spin_until(rclpy_node, lambda: len(rec.att) > 20, timeout=20.0)
    t0 = time.monotonic()
    spin_until(rclpy_node, lambda: time.monotonic() - t0 > 1.0, timeout=2.0)   # warm-up
    n0, t0 = len(rec.att), time.monotonic()
    spin_until(rclpy_node, lambda: time.monotonic() - t0 > 4.0, timeout=5.0)
    rate = (len(rec.att) - n0) / (time.monotonic() - t0)
    assert 48.0 < rate < 52.0, rate
    # A report covers the last 5 s of samples: take one published wholly after the warm-up,
    # so a start-up stall of the fresh processes is not counted as link latency.
    spin_until(rclpy_node, lambda: time.monotonic() - t0 > 5.2, timeout=2.0)
    n = len(rec.diag)
    assert spin_until(rclpy_node, lambda: any('latency_p99_ms' in d for d in rec.diag[n:]), 3.0)
    lat = float([d for d in rec.diag if 'latency_p99_ms' in d][-1]['latency_p99_ms'])
    print(f'realtime: {rate:.2f} Hz, /attitude -> /esc_command latency p99 {lat:.3f} ms')
    assert lat < 20.0


def _offline(phase_s, latency_s, duration_s):
    # The loop of plant_sim + attitude_controller (pid.yaml) re-simulated in-process: samples
    # at k dt + phase after the episode start, each command acting latency_s after its sample
    # (sub-step resolution), the setpoint of a sample the one stamped at or before it.
    import yaml
    from quad_attitude_control.law import AttitudeLaw
    from quad_plant_sim.stand import Stand
    from quad_scenarios.scenario import load_scenario
    params = yaml.safe_load(open(PID_FILE))['attitude_controller']['ros__parameters']
    law = AttitudeLaw(params['variant'], params)
    sc = load_scenario('pulse')
    stand = Stand({'sensor.noise': False})
    lat_sub = int(round(latency_s / stand.h))
    cmd = np.full(4, 1000.0)
    t, out = [], []
    for k in range(int(duration_s * 50)):
        tk = k * 0.02 + phase_s - 1.0           # one second of hover before the episode
        att, rates = stand.measure()
        t.append(tk)
        out.append(att[0])
        new = law.step(sc.setpoints(np.array([max(tk, 0.0)]))[0], att[0], rates[0])[0]
        stand.advance(cmd, n_substeps=lat_sub)
        cmd = np.array(new, dtype=float)
        stand.advance(cmd, n_substeps=20 - lat_sub)
    t, out = np.array(t), np.array(out)
    keep = t >= -0.1
    return t[keep], out[keep]


def _rms_difference_deg(a, b, t_grid, max_gap_s=0.045):
    # Grid points inside a gap of either recording (dropped best-effort samples) are skipped;
    # returns (RMS roll/pitch [deg], fraction of the grid compared).
    ok = np.ones(t_grid.size, bool)
    for t, _ in (a, b):
        i = np.clip(np.searchsorted(t, t_grid), 1, t.size - 1)
        ok &= (t[i] - t[i - 1]) <= max_gap_s
    g = t_grid[ok]
    ya = np.stack([np.interp(g, a[0], a[1][:, j]) for j in range(2)], axis=1)
    yb = np.stack([np.interp(g, b[0], b[1][:, j]) for j in range(2)], axis=1)
    return float(np.degrees(np.sqrt(np.mean((ya - yb) ** 2)))), float(ok.mean())


def _fly(start_node, rclpy_node, rec, mode, duration):
    # One Recorder for both runs: the player waits for 2 matched setpoint readers (the probe
    # and the controller), so the probe must have exactly one.
    rec.clear()
    rec.subscribe_attitude(mode)
    procs = [_plant(start_node, mode), _controller(start_node, mode)]
    assert spin_until(rclpy_node, lambda: len(rec.att) > 5, timeout=20.0)
    procs.append(start_node('quad_scenarios', 'setpoint_player', '--ros-args', '-p',
                            'scenario:=pulse', '-p', 'wait_for_subscribers:=2',
                            # Lockstep runs 10-100x real time: start the episode 60 s of
                            # simulated time (0.6-6 s of wall time) after the player's clock
                            # starts, so the schedule it sends then is ahead of the plant and
                            # of this probe's backlog of samples (10 s failed once at ~100x).
                            *(SIM[1:] + ['-p', 'start_delay_s:=60.0']
                              if mode == 'lockstep' else [])))
    assert spin_until(rclpy_node, lambda: len(rec.setpoints) > 0, timeout=20.0)
    start = min(rec.setpoints)
    w0 = time.monotonic()
    assert spin_until(rclpy_node, lambda: rec.att and rec.att[-1][0] > start + duration * 1e9,
                      timeout=duration + 30)
    wall = time.monotonic() - w0
    assert len(rec.setpoints) == 13, rec.setpoints          # every breakpoint of `pulse`
    stamps = np.array([a[0] for a in rec.att])
    arrived = np.array([a[1] for a in rec.att])
    late = [(st - start) / 1e9 for st, when in zip(rec.setpoints, rec.sp_arrival)
            if np.any((stamps >= st) & (arrived < when))]
    assert not late, f'{mode}: breakpoints arrived after samples of their stamps: {late}'
    lat = [float(d['latency_p50_ms']) for d in rec.diag if 'latency_p50_ms' in d]
    for p in reversed(procs):
        p.stop()
    traj = rec.trajectory(duration)
    return traj, wall, lat[-1] if lat else 0.0, traj[0][0] % 0.02


# The first 16 s of `pulse` (its +15 deg pulses and the start of the -15 deg ones on roll and
# pitch; the rest repeats them), not all 30 s: the bound separates a broken plant as well over
# 16 s as over 30 (offline, realtime ixx and iyy 20 % off: RMS 0.287 deg against a bound of
# 0.261 over 16 s, 0.296 against 0.268 over 30 s; docs/testing.md).
@pytest.mark.serial
def test_lockstep_faster_and_matches_realtime(start_node, rclpy_node):
    duration = 16.0
    rec = Recorder(rclpy_node)
    ls_traj, ls_wall, _, _ = _fly(start_node, rclpy_node, rec, 'lockstep', duration)
    rt_traj, _, rt_lat_ms, rt_phase = _fly(start_node, rclpy_node, rec, 'realtime', duration)
    grid = np.arange(0.0, duration - 0.1, 0.005)
    measured, covered = _rms_difference_deg(ls_traj, rt_traj, grid)
    explained, _ = _rms_difference_deg(_offline(0.0, 0.0, duration + 1),
                                       _offline(rt_phase, rt_lat_ms / 1e3, duration + 1), grid)
    print(f'lockstep: {duration:.0f} s in {ls_wall:.2f} s wall '
          f'({duration / ls_wall:.1f}x real time); '
          f'realtime link latency p50 {rt_lat_ms:.3f} ms, sample phase {rt_phase * 1e3:.1f} ms; '
          f'RMS(lockstep - realtime) roll/pitch = {measured:.4f} deg over {covered:.0%} of the '
          f'grid, explained by that latency and phase offline = {explained:.4f} deg')
    assert ls_wall < duration
    assert covered > 0.9
    assert measured <= 2.0 * explained + 0.05


def test_lockstep_reports_stall_when_controller_stops(start_node, rclpy_node):
    rec = Recorder(rclpy_node)
    plant = _plant(start_node, 'lockstep')
    ctrl = _controller(start_node, 'lockstep')
    assert spin_until(rclpy_node, lambda: len(rec.att) > 50, timeout=20.0)
    ctrl.stop()
    assert spin_until(rclpy_node, lambda: any(d['message'].startswith('stalled')
                                              for d in rec.diag), timeout=5.0)
    n = len(rec.att)
    assert spin_until(rclpy_node, lambda: len(rec.att) > n + 3, timeout=2.0)   # republishes
    assert plant.alive()
    stalled = [d for d in rec.diag if d['message'].startswith('stalled')][-1]
    assert int(stalled['stalls']) >= 1 and stalled['level'] == 1


# serial: under 4 parallel workers its second plant was not discovered within 30 s (once, on a
# clean clone at load 5); alone it passes in seconds.
@pytest.mark.serial
def test_lockstep_warns_when_another_node_publishes_its_clock(start_node, rclpy_node):
    """Two lockstep plants on one /clock (one namespace): each says so on /diagnostics."""
    rec = Recorder(rclpy_node)
    _plant(start_node, 'lockstep')
    assert spin_until(rclpy_node, lambda: len(rec.diag) >= 2, timeout=30.0)
    assert not any('/clock' in d['message'] for d in rec.diag), rec.diag[-1]
    start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
               '-p', 'mode:=lockstep', '-r', '__node:=plant_sim_b')
    assert spin_until(rclpy_node, lambda: any('another node publishes /clock' in d['message']
                                              for d in rec.diag), timeout=30.0), rec.diag[-1:]
    assert [d['level'] for d in rec.diag if '/clock' in d['message']][0] == 1
