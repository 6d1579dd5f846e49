"""
The controller's timing seen from outside: answer latency, and its stop after attitude loss.

Used by test/test_controller_safety.py and benchmarks/bench_controller_safety.py.

`answer_latencies`: the probe feeds /attitude at 50 Hz; the latency of each answer runs from
the probe's publish (system clock, just before it) to the controller's publish of the answer
(the DDS source timestamp of that /esc_command), so the probe's own reading delay on a loaded
machine is not in it; a sample never answered is counted apart. `longest_silence_ms`: the
longest time /esc_command stayed silent while a sample waited (a stall).

`AttitudeLossTrials`: the controller's own stop after its attitude source dies. A trial: the
real-time plant_sim (a process of its own) feeds the running controller until it answers
steadily, then it is killed with SIGKILL (no goodbye on the wire); the latency is the time from
the last /attitude sample to the controller's stop command (the first /esc_command stamped zero,
which answers no sample):
- the last sample: the newest of the last stamp the controller answered (its /controller/state,
  reliable) and the last /attitude the probe read; its header stamp is plant_sim's system clock
  when it published the sample;
- the stop: the DDS source timestamp of that /esc_command (the controller's system clock when it
  published it), the first one later than the last sample, read before or after the kill (a
  plant silent before its kill was stopped before it). Both stamps are on the one system clock
  of this machine, so neither the probe's own reading delay nor its load enters the figure.
The plant is started again for the next trial; the controller stays up (it clears its memories
when attitude comes back). `details` keeps, per trial, the first stops' source timestamps and
the probe's reading times from the last sample, to tell a late watchdog from a lost stop, and
how long the plant had been silent when it was killed.

`write_stalls`: the controller's own reports of DDS writes that blocked (its log): none may
happen on the project's transport (over Fast DDS shared memory a port left locked by a killed
process held a write ~1 s).
"""
import os
import re
import time

import numpy as np

SETTLE_S = 1.0          # flight before each kill [s]
STOP_WAIT_S = 1.5       # how long a trial waits for the stop [s]


class AttitudeLossTrials:
    """A probe node on the graph that counts the stop latency of each plant kill."""

    def __init__(self, node, spin, start_plant, namespace=''):
        """`spin(predicate, timeout)` spins `node`; `start_plant()` returns a Popen-like."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Imu, JointState
        ns = f"/{namespace.strip('/')}" if namespace.strip('/') else ''
        self.node, self.spin, self.start_plant = node, spin, start_plant
        self.attitude = []          # header stamps [ns]
        self.answered = []          # stamps the controller answered [ns]
        self.stops = []             # source timestamps of zero-stamped /esc_command [ns]
        self.received = []          # when the probe read each of them (system clock) [ns]
        self.details = []           # per trial: where its time went (`trial`)
        deep = QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(Imu, f'{ns}/attitude',
                                 lambda m: self.attitude.append(_ns(m.header.stamp)), deep)
        node.create_subscription(JointState, f'{ns}/controller/state',
                                 lambda m: self.answered.append(_ns(m.header.stamp)),
                                 QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE))
        node.create_subscription(JointState, f'{ns}/esc_command', self._on_esc,
                                 QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))

    def _on_esc(self, msg, info):
        if _ns(msg.header.stamp) == 0:
            self.stops.append(int(info['source_timestamp']))
            self.received.append(time.time_ns())

    def trial(self):
        """Run one trial; return the stop latency [ms] (None: no stop within STOP_WAIT_S)."""
        begin = len(self.stops)
        plant = self.start_plant()
        n = len(self.answered)
        if not self.spin(lambda: len(self.answered) > n + 25, 60.0):
            plant.kill()
            raise RuntimeError('the controller never answered the restarted plant_sim')
        self.spin(lambda: False, SETTLE_S)
        stops = len(self.stops)
        killed = time.time_ns()
        plant.kill()                    # SIGKILL: the process vanishes mid-period
        plant.wait()
        self.spin(lambda: len(self.stops) > stops, STOP_WAIT_S)
        last = max(self.answered[-1], max(self.attitude[-50:], default=0))
        # The first stop sent after the last sample, even if it came before the kill: a plant
        # silent for a while before it (a stall, or its samples lost on the way) was stopped
        # then, and counting from the first stop after the kill gave 305 ms for a stop that
        # left 86 ms after the last sample (it went quiet ~250 ms before the kill).
        after = [i for i in range(begin, len(self.stops)) if self.stops[i] > last]
        self.details.append({
            'last_ns': last,
            'silent_before_kill_ms': round((killed - last) * 1e-6, 1),
            'last_answered_ms': round((self.answered[-1] - last) * 1e-6, 2),
            'stops_ms': [round((self.stops[i] - last) * 1e-6, 2) for i in after[:3]],
            'read_ms': [round((self.received[i] - last) * 1e-6, 2) for i in after[:3]]})
        if not after:
            return None
        return (self.stops[after[0]] - last) * 1e-6


_STALL = re.compile(r'DDS write of (\S+) blocked (\d+) ms \(from ([\d.]+) s, system clock\)')


def write_stalls(log):
    """Return the blocked DDS writes the controller logged: [(topic, start [ns], end [ns])]."""
    return [(m[1], int(float(m[3]) * 1e9), int(float(m[3]) * 1e9) + int(m[2]) * 1_000_000)
            for m in _STALL.finditer(log)]


def answer_latencies(probe, seconds, during=()):
    """
    Feed /attitude at 50 Hz for `seconds`; return ({stamp: answer latency [ms]}, sent, answers).

    during: (offset [s], fn) pairs; fn() is called once, `offset` after the feed starts.

    sent: {stamp: the probe's publish time [ns]}; answers: {stamp: the answer's source timestamp
    [ns]}, both on the system clock.

    `probe` is test_controller_node.Probe (its node spun by its executor_for_test).
    """
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    answers = {}
    probe.node.create_subscription(
        JointState, 'esc_command',
        lambda m, info: answers.setdefault(_ns(m.header.stamp), info['source_timestamp']),
        QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    spin = probe.node.executor_for_test.spin_once
    sent = {}
    start = time.monotonic()
    end = start + seconds
    nxt = start
    due = sorted(during, key=lambda d: d[0])
    while time.monotonic() < end:
        while due and time.monotonic() - start >= due[0][0]:
            due.pop(0)[1]()
        t = time.time_ns()
        sent[probe.send_attitude()] = t
        nxt += 0.02
        while time.monotonic() < nxt:
            spin(timeout_sec=max(0.0, nxt - time.monotonic()))
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        spin(timeout_sec=0.01)
    return {s: (answers[s] - t) * 1e-6 for s, t in sent.items() if s in answers}, sent, answers


def longest_silence_ms(sent, answers):
    """
    Return the longest time [ms] the controller had a sample to answer and published nothing.

    For consecutive answers (to samples i < j, in stamp order): from the later of answer i and
    the send of sample i + 1 (something new to answer) to answer j. Steady answering gives the
    latency; a lost sample adds a period; a controller stalled for 223 ms gives ~223 ms. The
    probe's own pauses (nothing sent) do not count.
    """
    stamps = sorted(sent)
    nxt = {a: b for a, b in zip(stamps, stamps[1:])}
    done = [s for s in stamps if s in answers]
    gaps = [answers[j] - max(answers[i], sent[nxt[i]]) for i, j in zip(done, done[1:])]
    return max(gaps, default=0) * 1e-6


def _ns(stamp):
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def percentiles(latencies):
    """Return (p50, p99, max) [ms] of the measured latencies."""
    a = np.asarray(latencies, dtype=float)
    return (float(np.percentile(a, 50)), float(np.percentile(a, 99)), float(a.max()))


def load():
    """Return the 1-minute load average (for the figure's record)."""
    return round(os.getloadavg()[0], 2)
