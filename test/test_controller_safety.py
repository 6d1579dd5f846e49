"""
The controller's safety edges as real processes (issue 23, items 10 and 12).

- kill -9 of the real-time plant_sim: the controller's own stop command goes out within 100 ms
  of the last /attitude sample, at p99 over repeated trials (test/attitude_loss.py says how it is
  timed).
"""
import os

from conftest import spin_until
import pytest

from attitude_loss import AttitudeLossTrials, load, percentiles

TRIALS = int(os.environ.get('QUAD_ATTITUDE_LOSS_TRIALS', '12'))


@pytest.fixture
def controller(start_node):
    return start_node('quad_attitude_control', 'controller', '--ros-args',
                      '-p', "gains_search_path:=''")


def test_plant_kill_stops_within_100ms_of_the_last_attitude(controller, start_node, rclpy_node):
    from conftest import ROOT

    def plant():
        return start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file',
                          str(ROOT / 'config' / 'plant_sim.yaml'), '-p', 'mode:=realtime').proc

    trials = AttitudeLossTrials(rclpy_node, lambda p, t: spin_until(rclpy_node, p, t), plant)
    latencies = [trials.trial() for _ in range(TRIALS)]
    assert None not in latencies, latencies
    p50, p99, worst = percentiles(latencies)
    print(f'stop after attitude loss: p50 {p50:.1f} ms, p99 {p99:.1f} ms, max {worst:.1f} ms '
          f'over {len(latencies)} kills, load {load()}')
    assert p99 <= 100.0, (sorted(round(x, 1) for x in latencies), load())
