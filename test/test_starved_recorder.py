"""
A recorder the scheduler starves still writes every answer of a lockstep episode into its bag.

GIVEN `quad_experiments.demo` flying the identification scenario through the lockstep graph
WHEN its process (the recorder: GraphSession's readers) is stopped for 1.5 s at each of its
progress lines (every 10 s of simulated time) while plant_sim and the controller fly on THEN
each bag holds, for every /attitude sample, the /esc_command and the /controller/state stamped
with it, and identify accepts the bag.

The CI machine's recorder lost 81 % of /controller/state this way (a burst over the socket
buffer, repaired by the middleware seconds later) and the bag was written 0.05 s after the
last /attitude. On that code this test failed 2 of 5 runs (1134 and 2560 of 3000 samples
without a command; the loss depends on the scheduler); with the wait for the repairs, 0 of 4.
"""
import os
import signal
import subprocess
import sys
import time

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore


VARIANTS = ('pid', 'it2_fopid')   # two episodes, two bags


def _starve(proc, stop_s=1.5):
    """Stop `proc` for `stop_s` at each of its episode progress lines; return its output."""
    lines = []
    for line in proc.stdout:
        lines.append(line)
        if 's simulated' in line:           # "[1/1] pid   t =   10 / 60 s simulated"
            os.kill(proc.pid, signal.SIGSTOP)
            time.sleep(stop_s)
            os.kill(proc.pid, signal.SIGCONT)
    return ''.join(lines)


def _stamps(bag):
    store = get_typestore(Stores.ROS2_JAZZY)
    found = {}
    with Reader(bag) as reader:
        for connection, _, data in reader.messages():
            msg = store.deserialize_cdr(data, connection.msgtype)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            found.setdefault(connection.topic, set()).add(stamp)
    return found


def test_a_starved_recorder_keeps_every_answer(tmp_path):
    out = tmp_path / 'demo'
    demo = subprocess.Popen(
        [sys.executable, '-u', '-m', 'quad_experiments.demo', '--scenario', 'identify',
         '--variants', ','.join(VARIANTS), '--out', str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        log = _starve(demo)
        demo.wait(timeout=500)
    finally:
        if demo.poll() is None:
            os.kill(demo.pid, signal.SIGCONT)
            demo.kill()
    assert demo.returncode == 0, log[-3000:]
    for variant in VARIANTS:
        found = _stamps(out / 'bags' / variant)
        attitude = found['/attitude']
        assert len(attitude) >= 3000, (variant, len(attitude))
        for topic in ('/esc_command', '/controller/state'):
            lacking = attitude - found.get(topic, set())
            assert not lacking, f'{variant}: {len(lacking)} of {len(attitude)} lack {topic}'
    ident = subprocess.run(
        [sys.executable, '-m', 'quad_identification', str(out / 'bags' / 'pid'),
         '--out', str(tmp_path / 'twin.yaml'), '--quiet'], capture_output=True, text=True,
        timeout=300)
    assert ident.returncode == 0, ident.stdout[-2000:] + ident.stderr[-2000:]
