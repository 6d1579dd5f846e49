"""
serial_bridge stamps /attitude with the time the board took the sample, not the receipt time.

GIVEN the virtual Arduino behind the real serial_bridge over a pty WHEN the bridge is frozen
(SIGSTOP) for 150 ms, three times, so 7-8 telemetry frames wait in the pty and are read in one
batch THEN the /attitude stamps stay on the board's 20 ms grid: every step between consecutive
stamps is a whole number of periods within 2 ms. Before (receipt-time stamps) a batch got one
stamp: steps of ~0 ms, and on a loaded machine identify saw 286 of 3244 samples "missing"
(issue 26).

The steps are judged after the clock map's first window (clock_map.WINDOW_S, 50 frames): until
then the offset comes from the few deliveries seen so far, and a first frame that arrived late
(the bridge still starting, the machine loaded) gives stamps that are late until a faster one
arrives - a clean clone's run, with a busy process beside it, saw one 10.2 ms step at the
second stamp (2026-12-21). That is the map converging, not a batch.
"""
import os
import signal
import time

from conftest import executable, PYTHON, spin_until


def test_a_batch_of_queued_frames_keeps_its_sample_times(rclpy_node, start_process, tmp_path):
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu
    from quad_attitude_control import interface as itf
    link = str(tmp_path / 'stand')
    board = start_process(PYTHON, '-m', 'quad_serial_bridge.virtual_arduino', '--link', link)
    assert spin_until(rclpy_node, lambda: os.path.exists(link), timeout=30.0), board.log()
    bridge = start_process(executable('quad_serial_bridge', 'serial_bridge'),
                           '--ros-args', '-p', f'port:={link}')
    stamps = []
    rclpy_node.create_subscription(
        Imu, '/attitude', lambda m: stamps.append(itf.stamp_to_ns(m.header.stamp)),
        qos_profile_sensor_data)
    from quad_serial_bridge.clock_map import WINDOW_S
    settled = int(WINDOW_S * 50)
    assert spin_until(rclpy_node, lambda: len(stamps) >= settled + 5, timeout=60.0), bridge.log()
    for _ in range(3):
        os.kill(bridge.proc.pid, signal.SIGSTOP)
        time.sleep(0.15)
        os.kill(bridge.proc.pid, signal.SIGCONT)
        first = len(stamps)
        assert spin_until(rclpy_node, lambda: len(stamps) >= first + 25, timeout=30.0)
    steps = [(b - a) / 1e6 for a, b in zip(stamps, stamps[1:])]
    off_grid = [(i, round(s, 1)) for i, s in enumerate(steps)
                if i >= settled and (s < 18.0 or abs(s - 20.0 * round(s / 20.0)) > 2.0)]
    assert not off_grid, f'{len(off_grid)} of {len(steps)} stamp steps off the 20 ms grid: ' \
        f'{off_grid[:20]}'
