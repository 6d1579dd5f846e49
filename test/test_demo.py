"""
The main job end to end: `python -m quad_experiments.demo` through the real lockstep graph.

GIVEN a fresh output folder WHEN the demo flies two variants THEN report.json, report.md, the
figures and one MCAP bag per variant exist; report.json's metrics equal an independent
recomputation from the bag; a second run gives the same numbers; an interrupted run leaves no
node processes behind.
"""
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from quad_attitude_control import interface as itf
from quad_logging.bag import read_bag

VARIANTS = 'it2_fopid,pid'


def demo_env(tag):
    """The test's environment plus a tag that every process the demo starts inherits."""
    env = dict(__import__('os').environ)
    env['QUAD_DEMO_TEST_TAG'] = tag
    return env


def run_demo(out, tag, timeout=300):
    proc = subprocess.run(
        [sys.executable, '-m', 'quad_experiments.demo', '--variants', VARIANTS, '--out', str(out)],
        capture_output=True, text=True, timeout=timeout, env=demo_env(tag))
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads((out / 'report.json').read_text()), proc


def recompute_from_bag(bag_dir, duration_s, rate_hz):
    """Metrics from the bag alone: /attitude samples vs the /attitude_setpoint in effect."""
    topics = read_bag(bag_dir)
    attitude = {}
    for _, msg in topics[itf.absolute(itf.ATTITUDE_TOPIC)]:
        q = msg.orientation
        attitude[itf.stamp_to_ns(msg.header.stamp)] = itf.quaternion_to_euler(q.x, q.y, q.z, q.w)
    stamps = sorted(attitude)
    t0 = stamps[0]
    end = t0 + round(duration_s * 1e9) - round(1e9 / rate_hz) // 2
    stamps = [s for s in stamps if s <= end]
    setpoints = sorted((itf.stamp_to_ns(m.header.stamp) or t0,
                        (m.vector.x, m.vector.y, m.vector.z))
                       for _, m in topics[itf.absolute(itf.SETPOINT_TOPIC)])
    err = []
    for s in stamps:
        r = [v for t, v in setpoints if t <= s][-1]
        err.append([math.remainder(r[i] - attitude[s][i], 2 * math.pi) for i in range(3)])
    err = np.degrees(np.array(err))
    dt = 1.0 / rate_hz
    return {axis: {'iae': float(np.sum(np.abs(err[:, i])) * dt),
                   'mae': float(np.max(np.abs(err[:, i]))),
                   'rmse': float(np.sqrt(np.mean(err[:, i] ** 2)))}
            for i, axis in enumerate(itf.AXES)}


def tagged_processes(tag):
    """Return the pids of live processes whose environment carries `tag` (the demo's nodes)."""
    pids = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / 'environ').read_bytes()
        except OSError:
            continue
        if f'QUAD_DEMO_TEST_TAG={tag}'.encode() in environ.split(b'\0'):
            pids.append(int(entry.name))
    return pids


def test_demo_outputs_match_bags_and_repeat(tmp_path):
    # tags unique to this run: another session's demo on the same machine must not count
    tag_a, tag_b = (f'repeat-{x}-{os.getpid()}-{time.monotonic_ns()}' for x in 'ab')
    first, proc = run_demo(tmp_path / 'a', tag_a)
    out = tmp_path / 'a'
    for name in ('report.md', 'fig7_attitude.png', 'fig8_adaptive_gains.png',
                 'fig10_esc.png', 'fig11_errors.png', 'gwo_convergence.png'):
        assert (out / name).stat().st_size > 0, name
    assert 'IT2-FLC+FOPID' in proc.stdout and '101.38' in proc.stdout
    settings = first['settings']
    for variant in VARIANTS.split(','):
        assert (out / 'bags' / variant / 'metadata.yaml').exists()
        again = recompute_from_bag(out / 'bags' / variant, settings['duration_s'],
                                   settings['rate_hz'])
        for axis in itf.AXES:
            for metric in ('iae', 'mae', 'rmse'):
                assert first['variants'][variant][axis][metric] == pytest.approx(
                    again[axis][metric], rel=1e-9, abs=1e-9), (variant, axis, metric)
    # the flown episodes are held-out seed 1000, the seed study's first row, bit-identical
    study = first['seed_study']
    assert settings['sensor_seed'] == 1000 and study['settings']['seeds'][0] == 1000
    assert min(study['settings']['seeds']) >= 1000 and len(study['settings']['seeds']) >= 30
    for variant in VARIANTS.split(','):
        graph_J = sum(first['variants'][variant][axis]['iae'] for axis in itf.AXES)
        row = study['summary']['variants'][variant]
        assert graph_J == pytest.approx(row['per_seed']['measured'][0], rel=1e-9), variant
    md = (out / 'report.md').read_text()
    assert 'come from the seed study' in md and 'Wilcoxon' in md and '[deg s]' in md
    assert 'floor' in md
    second, _ = run_demo(tmp_path / 'b', tag_b)
    assert second['variants'] == first['variants']
    assert tagged_processes(tag_a) == [] and tagged_processes(tag_b) == []


def test_interrupted_demo_leaves_no_processes(tmp_path):
    tag = f'interrupt-{time.monotonic_ns()}'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'quad_experiments.demo', '--variants', VARIANTS,
         '--out', str(tmp_path)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env=demo_env(tag))
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(tagged_processes(tag)) < 3:
        time.sleep(0.2)
    assert len(tagged_processes(tag)) >= 3, 'the demo did not start its two nodes'
    time.sleep(2.0)                       # mid-flight, not during start-up
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and tagged_processes(tag):
        time.sleep(0.1)
    assert tagged_processes(tag) == []


@pytest.mark.parametrize('args,message', [
    (['--scenario', 'pulsee'], "--scenario: Scenario 'pulsee' not found"),
    (['--variants', 'it2_fopid,pdi'], r'--variants: unknown variant\(s\) pdi'),
    (['--plant-params', 'config/tuned/pid.yaml'], 'no `plant_sim: ros__parameters:`'),
    (['--namespace', 'stand-2'], 'not a ROS namespace'),
])
def test_wrong_input_one_line_before_anything_flies(tmp_path, args, message):
    proc = subprocess.run([sys.executable, '-m', 'quad_experiments.demo', '--out',
                           str(tmp_path / 'out'), *args], capture_output=True, text=True,
                          timeout=120, env=demo_env('wrong-input'))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(message, lines[0]), proc.stderr
    assert not (tmp_path / 'out').exists()                  # nothing started, nothing written
