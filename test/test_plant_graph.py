"""
plant_sim in a real graph: real-time rate, lockstep speed and agreement, stall reporting.

The controller is test/pd_controller.py (plain rclpy), standing in for attitude_controller so
the plant is tested on its own; every node is a separate process on an isolated domain.
"""
import sys
import time

from conftest import PYTHON, ROOT, spin_until
import numpy as np
import pytest

PD = str(ROOT / 'test' / 'pd_controller.py')
PLANT_FILE = str(ROOT / 'config' / 'plant_sim.yaml')
SIM = ['--ros-args', '-p', 'use_sim_time:=true']


class Recorder:
    """Subscribe /attitude, /attitude_setpoint and /diagnostics of the graph on a probe node."""

    def __init__(self, node):
        """Create the subscriptions."""
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Vector3Stamped
        from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu
        sys.path.insert(0, str(ROOT / 'src' / 'quad_attitude_control'))
        from quad_attitude_control import interface
        self.i = interface
        self.att, self.setpoints, self.diag = [], [], []
        node.create_subscription(Imu, '/attitude', self._att, qos_profile_sensor_data)
        node.create_subscription(Vector3Stamped, '/attitude_setpoint', self._sp, QoSProfile(
            depth=100, reliability=ReliabilityPolicy.RELIABLE))
        node.create_subscription(DiagnosticArray, '/diagnostics', self._diag, 10)

    def _att(self, m):
        q = m.orientation
        self.att.append((self.i.stamp_to_ns(m.header.stamp), time.monotonic(),
                         self.i.quaternion_to_euler(q.x, q.y, q.z, q.w)))

    def _sp(self, m):
        self.setpoints.append(self.i.stamp_to_ns(m.header.stamp))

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


def test_realtime_keeps_50_hz(start_node, start_process, rclpy_node):
    rec = Recorder(rclpy_node)
    _plant(start_node, 'realtime')
    start_process(PYTHON, PD)
    assert spin_until(rclpy_node, lambda: len(rec.att) > 20, timeout=15.0)
    n0, t0 = len(rec.att), time.monotonic()
    spin_until(rclpy_node, lambda: time.monotonic() - t0 > 5.0, timeout=6.0)
    rate = (len(rec.att) - n0) / (time.monotonic() - t0)
    assert 48.0 < rate < 52.0, rate
    assert spin_until(rclpy_node, lambda: any('latency_p99_ms' in d for d in rec.diag), 3.0)
    lat = float([d for d in rec.diag if 'latency_p99_ms' in d][-1]['latency_p99_ms'])
    print(f'realtime: {rate:.2f} Hz, /attitude -> /esc_command latency p99 {lat:.3f} ms')
    assert lat < 20.0


def _offline(phase_s, latency_s, duration_s):
    # The loop of plant_sim + pd_controller re-simulated: samples at k dt + phase after the
    # episode start, each command acting latency_s after its sample (sub-step resolution).
    sys.path.insert(0, str(ROOT / 'test'))
    from pd_controller import pd_esc
    from quad_plant_sim.stand import Stand
    from quad_tuning.scenario import load_scenario
    sc = load_scenario('pulse')
    stand = Stand({'sensor.noise': False})
    lat_sub = int(round(latency_s / stand.h))
    cmd = np.full(4, 1000.0)
    t, out = [], []
    for k in range(int(duration_s * 50)):
        tk = k * 0.02 + phase_s - 1.0           # the episode starts 1 s after the first sample
        att, rates = stand.measure()
        t.append(tk)
        out.append(att[0])
        new = pd_esc(att[0], rates[0], sc.setpoints(np.array([max(tk, 0.0)]))[0])
        stand.advance(cmd, n_substeps=lat_sub)
        cmd = new
        stand.advance(cmd, n_substeps=20 - lat_sub)
    t, out = np.array(t), np.array(out)
    keep = t >= -0.1
    return t[keep], out[keep]


def _rms_difference_deg(a, b, t_grid):
    ya = np.stack([np.interp(t_grid, a[0], a[1][:, j]) for j in range(2)], axis=1)
    yb = np.stack([np.interp(t_grid, b[0], b[1][:, j]) for j in range(2)], axis=1)
    return float(np.degrees(np.sqrt(np.mean((ya - yb) ** 2))))


def test_lockstep_faster_and_matches_realtime(start_node, start_process, rclpy_node):
    duration = 30.0
    runs = {}
    for mode in ('lockstep', 'realtime'):
        rec = Recorder(rclpy_node)
        plant = _plant(start_node, mode)
        pd = start_process(PYTHON, PD, *(SIM if mode == 'lockstep' else []))
        assert spin_until(rclpy_node, lambda: len(rec.att) > 5, timeout=15.0)
        player = start_node('quad_tuning', 'setpoint_player', '--ros-args', '-p',
                            'scenario:=pulse', *(SIM[1:] if mode == 'lockstep' else []))
        assert spin_until(rclpy_node, lambda: len(rec.setpoints) > 0, timeout=15.0)
        start = min(rec.setpoints)
        w0 = time.monotonic()
        assert spin_until(rclpy_node, lambda: rec.att and rec.att[-1][0] > start + duration * 1e9,
                          timeout=duration + 20)
        wall = time.monotonic() - w0
        lat = [float(d['latency_p50_ms']) for d in rec.diag if 'latency_p50_ms' in d]
        runs[mode] = (rec.trajectory(duration), wall, lat[-1] if lat else 0.0,
                      ((rec.att[0][0] - start) / 1e9) % 0.02)
        for p in (player, pd, plant):
            p.stop()
    (ls_traj, ls_wall, _, _), (rt_traj, rt_wall, rt_lat_ms, rt_phase) = (runs['lockstep'],
                                                                        runs['realtime'])
    grid = np.arange(0.0, duration - 0.1, 0.005)
    measured = _rms_difference_deg(ls_traj, rt_traj, grid)
    explained = _rms_difference_deg(_offline(0.0, 0.0, duration + 1),
                                    _offline(rt_phase, rt_lat_ms / 1e3, duration + 1), grid)
    print(f'lockstep: 30 s in {ls_wall:.2f} s wall ({duration / ls_wall:.1f}x real time); '
          f'realtime link latency p50 {rt_lat_ms:.3f} ms, sample phase {rt_phase * 1e3:.1f} ms; '
          f'RMS(lockstep - realtime) roll/pitch = {measured:.4f} deg, explained by that latency '
          f'and phase offline = {explained:.4f} deg')
    assert ls_wall < duration
    assert measured <= 2.0 * explained + 0.05


def test_lockstep_reports_stall_when_controller_stops(start_node, start_process, rclpy_node):
    rec = Recorder(rclpy_node)
    plant = _plant(start_node, 'lockstep')
    pd = start_process(PYTHON, PD, *SIM)
    assert spin_until(rclpy_node, lambda: len(rec.att) > 50, timeout=15.0)
    pd.stop()
    assert spin_until(rclpy_node, lambda: any(d['message'].startswith('stalled')
                                               for d in rec.diag), timeout=5.0)
    n = len(rec.att)
    assert spin_until(rclpy_node, lambda: len(rec.att) > n + 3, timeout=2.0)   # republishes
    assert plant.alive()
    stalled = [d for d in rec.diag if d['message'].startswith('stalled')][-1]
    assert int(stalled['stalls']) >= 1 and stalled['level'] == 1
