"""
The paper's HIL experiment in software (issue 24): `python -m quad_experiments.hil`, both paths.

GIVEN the one command of each path, run as a user runs it, on a short piece of the pulse
scenario (held-out noise seed 1000, the PID preset's committed gains) WHEN it flies
- hil: controller -> serial_bridge -> pty at 115200 baud -> virtual Arduino, real time;
- fil: the same with the compiled quad_stand.elf in simavr in lockstep with the stand model
  (its MPU6050 fed by the plant, its D4..D7 pulses driving it), on the board's simulated time
THEN it exits 0 and writes the report, Fig. 9, Fig. 10 and one bag per episode that rosbags and
mcap-ros2-support both decode, with /attitude, /esc_command and /esc_applied (the pulses the
board applied, armed in every frame); and the stand tracked the roll step.

Tolerance of the tracking check (both paths): the roll setpoint steps 0 -> 15 deg at t = 2 s.
In the batch simulation the PID preset reaches 90 % of it within 0.3 s and settles within
+-0.5 deg of it by 1 s after the step, with pitch and yaw within +-0.2 deg of 0 (sensor noise
sigma ~0.05 deg). The serial link adds one telemetry period of delay at most (20 ms); the
firmware adds its complementary filter (tau 0.5 s, gyro-dominated within a second) and the
MPU's 16-bit quantisation (0.0076 deg/s per LSB on the gyro). None of them moves the settled
error by more than a fraction of a degree, so the test asks: 90 % of the step within 0.5 s,
|roll - 15 deg| <= 1.5 deg over the last second and |pitch|, |yaw| <= 1 deg throughout. A stand
that did not arm, a firmware that ignores the MPU, or pulses that do not drive the plant fail
it at once (the roll stays at 0).
"""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import PYTHON
from test_bags import read_with_mcap, read_with_rosbags

# The whole module runs in the wall-clock pass (test/conftest.py, docs/testing.md): its nodes
# run on the wall clock (the bridge's 100 ms fail-safes, real-time playback or discovery), and
# beside 3 workers and CPU-bound tests on 2 cores they failed in a clean-clone run
# (2026-12-20); beside each other, with nothing CPU-heavy running, they hold. Its tests with a
# strict time bound are marked serial as well: they run alone, in the serial pass.
pytestmark = pytest.mark.wallclock

DEG = np.pi / 180.0


def _run(path, duration, tmp_path):
    out = tmp_path / path
    cmd = [PYTHON, '-m', 'quad_experiments.hil', '--path', path, '--variants', 'pid',
           '--seeds', '1', '--duration', str(duration), '--no-sim', '--out', str(out)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    print(run.stderr[-3000:])
    assert run.returncode == 0, run.stderr[-3000:]
    return out


def _check(out, duration):
    doc = json.loads((out / 'report.json').read_text())
    (episode,) = doc['episodes'].values()
    print(json.dumps(episode, indent=1))
    for name in ('report.md', 'fig9_attitude.png', 'fig10_esc_applied.png'):
        assert (out / name).stat().st_size > 0, name
    (bag,) = (out / 'bags').iterdir()
    by_rosbags, _ = read_with_rosbags(bag)
    by_mcap, _ = read_with_mcap(bag)
    assert len(by_rosbags) == len(by_mcap)
    topics = {t for t, _, _ in by_mcap}
    assert {'/attitude', '/esc_command', '/esc_applied', '/attitude_setpoint'} <= topics
    applied = [m for t, _, m in by_mcap if t == '/esc_applied']
    assert len(applied) >= 0.95 * 50 * duration
    assert all(m.effort[4] == 1.0 for m in applied), 'the board was not armed in every frame'
    # the attitude as recorded: t from the first sample, euler from the quaternion
    att = [(t, m.orientation) for topic, t, m in by_rosbags if topic == '/attitude']
    t = np.array([a[0] for a in att], dtype=float)
    t = (t - t[0]) / 1e9
    q = np.array([(o.x, o.y, o.z, o.w) for _, o in att])
    x, y, z, w = q.T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)) / DEG
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)) / DEG
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) / DEG
    rise = t[np.argmax((t >= 2.0) & (roll >= 13.5))] - 2.0
    print(f'rise to 90 %: {rise:.3f} s; settled roll error max '
          f'{np.max(np.abs(roll[t >= duration - 1.0] - 15.0)):.3f} deg; |pitch| max '
          f'{np.max(np.abs(pitch)):.3f}, |yaw| max {np.max(np.abs(yaw)):.3f} deg')
    assert np.any((t >= 2.0) & (roll >= 13.5)) and 0.0 < rise <= 0.5
    assert np.max(np.abs(roll[t >= duration - 1.0] - 15.0)) <= 1.5
    assert np.max(np.abs(pitch)) <= 1.0 and np.max(np.abs(yaw)) <= 1.0
    return episode


def test_hil_through_the_virtual_board(tmp_path):
    _check(_run('hil', 4.0, tmp_path), 4.0)


@pytest.mark.skipif(not (shutil.which('avr-gcc') and shutil.which('gcc')),
                    reason='the AVR toolchain is missing (scripts/apt-packages.txt)')
def test_fil_short_episode_through_the_firmware(tmp_path):
    episode = _check(_run('fil', 4.0, tmp_path), 4.0)
    factor = episode['realtime_factor']
    print(f'FIL real-time factor (median per second): {factor:.2f}', file=sys.stderr)
    assert factor > 0.0
