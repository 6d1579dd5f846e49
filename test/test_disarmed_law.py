"""
The controller's law does not integrate while the stand is disarmed (controller_node.py).

GIVEN the real controller (PID, roll Ki 1.0) behind serial_bridge and the virtual Arduino over a
pty, the stand resting at 8.6 deg of roll with the sensor noise off and never armed WHEN the
controller answers 3 s of /attitude THEN its roll torque is the proportional term alone (the
integral held at reset: |u - Kp e| within one step's Ki e Ts), /diagnostics says stand_armed
false, and after ~/arm it says true. Before: the law integrated the resting error for as long
as the stand stood (here to its clamp, pid_i_limit 0.2 N m, within 1.5 s; the HIL runner's FIL
arming kicked the stand to -12 deg after 0.5 s of a decaying estimate), and the arming started
from that integral.
"""
import os

from conftest import spin_until
from test_serial_bridge import _start_board, Graph

TILT_RAD = 0.15
KP, KI = 0.5, 1.0


def _state(msg, name):
    return msg.position[list(msg.name).index(name)]


def _stand_armed(diag):
    for array in reversed(diag):
        for status in array.status:
            if status.name == 'attitude_controller':
                return next(kv.value for kv in status.values if kv.key == 'stand_armed')
    return None


def test_the_law_is_held_at_reset_while_the_stand_is_disarmed(rclpy_node, tmp_path, start_node,
                                                              start_process):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    graph = Graph(rclpy_node, tmp_path)
    board = _start_board(start_process, graph, '--plant', f'initial.roll={TILT_RAD}',
                         '--plant', 'sensor.noise=false')
    assert spin_until(rclpy_node, lambda: os.path.exists(graph.link), timeout=30.0), board.log()
    bridge = start_node('quad_serial_bridge', 'serial_bridge', '--ros-args', '-p',
                        f'port:={graph.link}')
    assert spin_until(rclpy_node, lambda: len(graph.attitude) > 10, timeout=30.0), bridge.log()
    states = []
    rclpy_node.create_subscription(JointState, '/controller/state', states.append,
                                   QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    controller = start_node('quad_attitude_control', 'controller', '--ros-args', '-p',
                            'variant:=pid', '-p', f'roll.pid_kp:={KP}', '-p',
                            f'roll.pid_ki:={KI}', '-p', 'roll.pid_kd:=0.0')
    assert spin_until(rclpy_node, lambda: len(states) >= 150, timeout=120.0), controller.log()
    late = states[50:150]
    errors = [_state(m, 'roll.e') for m in late]
    assert min(errors) <= -0.9 * TILT_RAD, errors[:5]     # the stand rests tilted: e ~ -0.15
    # each step starts from the reset and integrates once: Ki e Ts = 0.003 N m, then reset again
    excess = [abs(_state(m, 'roll.u') - KP * _state(m, 'roll.e')) for m in late]
    one_step = KI * TILT_RAD * 0.02
    assert max(excess) <= 1.5 * one_step, f'the disarmed law integrated: |u - Kp e| up to ' \
        f'{max(excess):.4f} N m (one step: {one_step:.4f})'
    assert spin_until(rclpy_node, lambda: _stand_armed(graph.diag) is not None, timeout=10.0)
    assert _stand_armed(graph.diag).startswith('false'), _stand_armed(graph.diag)
    assert graph.arm().success
    assert spin_until(rclpy_node, lambda: _stand_armed(graph.diag) == 'true', timeout=10.0), \
        _stand_armed(graph.diag)
    graph.arm(False)
