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
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import PYTHON
from test_bags import read_with_mcap, read_with_rosbags

# The whole module runs in the serial pass (test/conftest.py, docs/testing.md): its nodes run
# on the wall clock (the bridge's 100 ms fail-safes, real-time playback or discovery), and
# beside 3 other workers on 2 cores they failed in a clean-clone run (2026-12-20).
pytestmark = pytest.mark.serial

DEG = np.pi / 180.0


def _run(path, duration, tmp_path, extra=(), ok=True, name=None):
    out = tmp_path / (name or path)
    cmd = [PYTHON, '-m', 'quad_experiments.hil', '--path', path, '--variants', 'pid',
           '--seeds', '1', '--duration', str(duration), '--no-sim', '--out', str(out), *extra]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    print(run.stderr[-3000:])
    if ok:
        assert run.returncode == 0, run.stderr[-3000:]
        return out
    return run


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


def _children(pid):
    """Return {pid: command line} of every descendant of `pid` (from /proc)."""
    out, todo = {}, [pid]
    while todo:
        parent = todo.pop()
        for path in Path('/proc').glob(f'{parent}/task/*/children'):
            for child in path.read_text().split():
                try:
                    out[int(child)] = Path(f'/proc/{child}/cmdline').read_bytes().replace(
                        b'\0', b' ').decode()
                except OSError:
                    continue
                todo.append(int(child))
    return out


def _starve(runner, stop_s, every_s, done):
    """Freeze the runner's controller process (SIGSTOP) for stop_s every every_s until done."""
    pid = None
    while pid is None and not done.is_set():
        pid = next((c for c, cmd in _children(runner.pid).items()
                    if 'lib/quad_attitude_control/controller' in cmd), None)
        time.sleep(0.1)
    while not done.wait(every_s - stop_s):
        try:
            os.kill(pid, signal.SIGSTOP)
            time.sleep(stop_s)
            os.kill(pid, signal.SIGCONT)
        except ProcessLookupError:
            return


@pytest.mark.skipif(not (shutil.which('avr-gcc') and shutil.which('gcc')),
                    reason='the AVR toolchain is missing (scripts/apt-packages.txt)')
def test_fil_cost_does_not_depend_on_a_starved_controller(tmp_path):
    """
    GIVEN the same 4 s FIL episode (PID, seed 1000) WHEN flown as is and with its controller
    process frozen (SIGSTOP) for 150 ms every 0.4 s, as a loaded machine starves it, beside two
    busy loops THEN the costs agree within 10 % (and each took one attempt).

    The loop runs in lockstep on the board's simulated time: every command is applied 4 ms of
    simulated time after the frame it answers and /attitude carries the frame's own time, so a
    late answer delays the loop, not the command. What still depends on wall time is this
    runner's reset and start relative to the board (the firmware's complementary filter and
    the controller's memories at t0): measured 2.37 / 2.40 / 2.30 / 2.36 / 2.41 deg s alone or
    beside two busy loops at load 9-13, a 4 % spread. Before the fix the bridge's re-send of
    the last command (after 22 ms of wall time without /esc_command) released the simulation,
    which ran on with the stale command (5.15-5.52 deg s at load 10): 10 % leaves over twice
    the measured spread and catches that.
    """
    import threading

    def cost(name, starve):
        out = tmp_path / name
        cmd = [PYTHON, '-m', 'quad_experiments.hil', '--path', 'fil', '--variants', 'pid',
               '--seeds', '1', '--duration', '4', '--no-sim', '--out', str(out)]
        runner = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True)
        done = threading.Event()
        thread = threading.Thread(target=_starve, args=(runner, 0.15, 0.4, done))
        if starve:
            thread.start()
        try:
            _, err = runner.communicate(timeout=900)
        finally:
            done.set()
        print(err[-2000:])
        assert runner.returncode == 0, err[-3000:]
        (episode,) = json.loads((out / 'report.json').read_text())['episodes'].values()
        assert episode['attempts'] == 1, episode
        return episode['J']

    alone = cost('alone', False)
    busy = [subprocess.Popen([PYTHON, '-c', 'while True: pass']) for _ in range(2)]
    try:
        starved = cost('starved', True)
    finally:
        for proc in busy:
            proc.kill()
            proc.wait()
    print(f'FIL J alone {alone:.3f}, controller starved beside two busy loops {starved:.3f}')
    assert abs(starved - alone) <= 0.10 * alone


def test_hil_rejects_an_episode_with_a_watchdog_stop(tmp_path):
    """
    GIVEN the controller's /attitude watchdog at 25 ms (its stop goes out 10 ms after every
    50 Hz sample, while serial_bridge stays armed and flies it, as in the starved episode that
    cost 204.6 deg s) WHEN the HIL runner flies THEN it flies every attempt again, naming the
    watchdog's stops, and exits 1 with no episode averaged in.
    """
    run = _run('hil', 2.0, tmp_path, extra=('--controller-param', 'watchdog_s:=0.025'), ok=False)
    assert run.returncode == 1
    assert run.stderr.count("of the controller's /attitude watchdog") >= 1, run.stderr[-3000:]
    assert 'no episode completed' in run.stderr


def test_episode_problems_names_every_starved_episode():
    """GIVEN an episode's counts WHEN judged THEN each kind of starvation rejects it."""
    from quad_experiments.hil import episode_problems
    good = {'coverage': 1.0, 'armed_fraction': 1.0}
    assert episode_problems(good, 0, 0, 0) == (None, None)
    assert 'disarmed in flight' in episode_problems(good, 1, 0, 0)[0]
    assert 'watchdog' in episode_problems(good, 0, 3, 0)[0]
    assert 'lockstep' in episode_problems(good, 0, 0, 1)[0]
    assert '90.0 % of the samples' in episode_problems(dict(good, coverage=0.9), 0, 0, 0)[0]
    assert 'armed in 50.0 %' in episode_problems(dict(good, armed_fraction=0.5), 0, 0, 0)[0]
    why, mark = episode_problems(dict(good, coverage=0.99), 0, 0, 0)
    assert why is None and mark == '1.0 % of the samples missing here'


@pytest.mark.skipif(not (shutil.which('avr-gcc') and shutil.which('gcc')),
                    reason='the AVR toolchain is missing (scripts/apt-packages.txt)')
def test_fil_nonlinear_fopid_costs_what_the_simulation_does(tmp_path):
    """
    GIVEN the committed IT2-FLC + nonlinear FOPID (yaw's D term F3 = k31 |x|^1.435) WHEN it
    flies the pulse scenario's first 8 s through the firmware (roll and pitch both at 15 deg
    from 4 s on) THEN its cost is at most 10 % above the batch simulation's on the same seed
    (and not below 70 % of it).

    The board's gyro reads body rates; serial_bridge published them on /attitude as the Euler
    rates the controller's e-dot takes, so at 15 deg of roll a pitch rate reached yaw's e-dot
    as -0.26 x itself and the yaw axis limit-cycled at ~4 Hz while both were tilted (30 s:
    40.34 deg s against the simulation's 23.95; python -m quad_experiments.fil_causes puts the
    same cause in the simulation; 8 s: 5.25 against 4.38). FIL is not dearer than the
    simulation otherwise: its loop has less delay (5 ms of sensor delay at 200 Hz and 4 ms of
    link against one 20 ms sample) and the firmware's filter smooths the measured noise, so
    fil_causes' model of it flies these 8 s at 3.71 (-15 %), and the 30 s flights of every
    variant cost 3-6 % less than the simulation. 10 % above leaves the run-to-run spread of
    FIL (3-4 %, the episode's start against the board in wall time) twice over.
    """
    out = tmp_path / 'nl'
    cmd = [PYTHON, '-m', 'quad_experiments.hil', '--path', 'fil', '--variants', 'it2_nl_fopid',
           '--seeds', '1', '--duration', '8', '--out', str(out)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    print(run.stderr[-3000:])
    assert run.returncode == 0, run.stderr[-3000:]
    doc = json.loads((out / 'report.json').read_text())
    (episode,) = doc['episodes'].values()
    (sim,) = doc['summary']['it2_nl_fopid']['sim_J_per_seed']
    print(f'FIL J {episode["J"]:.3f} (yaw IAE {episode["yaw"]["iae"]:.3f}), sim J {sim:.3f}')
    assert 0.70 * sim <= episode['J'] <= 1.10 * sim


@pytest.mark.skipif(not (shutil.which('avr-gcc') and shutil.which('gcc')),
                    reason='the AVR toolchain is missing (scripts/apt-packages.txt)')
def test_fil_second_episode_on_one_board_costs_as_the_first(tmp_path):
    """
    GIVEN one FIL board WHEN the same 4 s PID episode (seed 1000) is flown twice in a row
    (--repeat 2) THEN the second costs what the first does, within 12 %.

    The 4 s episode ends at the 15 deg roll step. Two carry-overs made the second dearer:
    - the runner armed the next attempt with the controller still at that setpoint, so the
      1 s spin-up ramp flew the stand to 15 deg and the episode's reset hid that tilt from the
      firmware's complementary filter (old runner: 2.60 then 4.84 deg s); it now holds the
      episode's first setpoint before arming;
    - the reset itself: the stand ends the episode at 15 deg, the reset puts it level, the
      filter's estimate decays over its 0.5 s, and the controller (running while disarmed,
      roll Ki 1.2 in the committed PID since 0fbedbb) integrated that decay, so the arming
      kicked the stand to -12 deg (4.55, 5.88, 6.04 deg s for three in a row; CI failed on it,
      5.90 vs 4.52). The runner now waits until the board reads the stand level, then resets
      the controller again (4.54, 4.60, 4.57).
    12 %: single 4 s episodes have cost 4.52-4.78 with these gains, a 6 % spread (the noise
    the controller sees depends on where in the board's 20 ms frame the wall-clock reset
    lands); the carry-over was +25-33 %, the old one +86 %.
    """
    out = _run('fil', 4.0, tmp_path, extra=('--repeat', '2'))
    episodes = json.loads((out / 'report.json').read_text())['episodes']
    first, second = episodes['pid_s1000']['J'], episodes['pid_s1000_r2']['J']
    print(f'FIL J first {first:.3f}, second on the same board {second:.3f}')
    assert abs(second - first) <= 0.12 * first
