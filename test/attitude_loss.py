"""
The controller's own stop after its attitude source dies: kill -9 of plant_sim, repeated.

Used by test/test_controller_safety.py and benchmarks/bench_controller_safety.py. A trial: the
real-time plant_sim (a process of its own) feeds the running controller until it answers
steadily, then it is killed with SIGKILL (no goodbye on the wire); the latency is the time from
the last /attitude sample to the controller's stop command (the first /esc_command stamped zero,
which answers no sample):
- the last sample: the newest of the last stamp the controller answered (its /controller/state,
  reliable) and the last /attitude the probe read; its header stamp is plant_sim's system clock
  when it published the sample;
- the stop: the DDS source timestamp of that /esc_command (the controller's system clock when it
  published it). Both stamps are on the one system clock of this machine, so neither the probe's
  own reading delay nor its load enters the figure.
The plant is started again for the next trial; the controller stays up (it clears its memories
when attitude comes back).
"""
import os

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

    def trial(self):
        """Run one trial; return the stop latency [ms] (None: no stop within STOP_WAIT_S)."""
        plant = self.start_plant()
        n = len(self.answered)
        if not self.spin(lambda: len(self.answered) > n + 25, 60.0):
            plant.kill()
            raise RuntimeError('the controller never answered the restarted plant_sim')
        self.spin(lambda: False, SETTLE_S)
        stops = len(self.stops)
        plant.kill()                    # SIGKILL: the process vanishes mid-period
        plant.wait()
        self.spin(lambda: len(self.stops) > stops, STOP_WAIT_S)
        if len(self.stops) == stops:
            return None
        last = max(self.answered[-1], max(self.attitude[-50:], default=0))
        return (self.stops[stops] - last) * 1e-6


def _ns(stamp):
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def percentiles(latencies):
    """Return (p50, p99, max) [ms] of the measured latencies."""
    a = np.asarray(latencies, dtype=float)
    return (float(np.percentile(a, 50)), float(np.percentile(a, 99)), float(a.max()))


def load():
    """Return the 1-minute load average (for the figure's record)."""
    return round(os.getloadavg()[0], 2)
