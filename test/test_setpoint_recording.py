"""
The setpoint schedule is recordable: `ros2 bag record` started after setpoint_player's burst.

Issue 26: the player sends its whole schedule at once when the controller has matched; a
recorder started after that (as docs/your_stand.md has the user do) got no /attitude_setpoint
from a volatile writer, and the identification then fitted without setpoints, silently. The
writer is transient local now: the late recorder adapts its request to the offer and gets every
breakpoint, and the bag's offered QoS says transient local (so `ros2 bag play` offers it again).
The controller-like reader here is volatile + reliable, as the controller's: it still matches.
"""
import signal
import subprocess
import sys
import time

from geometry_msgs.msg import Vector3Stamped
from quad_attitude_control import interface as itf
from quad_scenarios.scenario import load_scenario
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

from conftest import spin_until

SETPOINT = itf.absolute(itf.SETPOINT_TOPIC)


def test_a_recorder_started_after_the_burst_gets_the_whole_schedule(
        start_node, rclpy_node, tmp_path):
    changes = load_scenario('pulse').setpoint_changes()
    seen = []
    rclpy_node.create_subscription(          # the controller's QoS: reliable, volatile
        Vector3Stamped, SETPOINT, seen.append,
        QoSProfile(depth=itf.SETPOINT_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
    # No controller here: the player waits for this probe's reader instead (wait_for_nodes).
    player = start_node('quad_scenarios', 'setpoint_player', '--ros-args',
                        '-p', 'scenario:=pulse', '-p', 'start_delay_s:=0.2',
                        '-p', f'wait_for_nodes:=/{rclpy_node.get_name()}')
    assert spin_until(rclpy_node, lambda: len(seen) >= len(changes), timeout=30), \
        (len(seen), player.log())
    bag = tmp_path / 'late'
    log = tmp_path / 'record.log'
    with open(log, 'w') as err_file:
        rec = subprocess.Popen([sys.executable, '-m', 'ros2cli_lite', 'bag', 'record', '-o',
                                str(bag), SETPOINT], stdout=subprocess.DEVNULL,
                               stderr=err_file, text=True)
    deadline = time.monotonic() + 60
    while f"Subscribed to topic '{SETPOINT}'" not in log.read_text():
        assert time.monotonic() < deadline and rec.poll() is None, log.read_text()
        time.sleep(0.2)
    time.sleep(2.0)                          # matching, the history's delivery
    rec.send_signal(signal.SIGINT)
    try:
        rec.wait(timeout=30)
    except subprocess.TimeoutExpired:
        rec.kill()
        raise AssertionError('ros2 bag record did not stop on SIGINT:\n' + log.read_text())
    err = log.read_text()
    assert rec.returncode == 0, err
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == SETPOINT]
        assert conns, f'no {SETPOINT} in the bag:\n{err}'
        offered = conns[0].ext.offered_qos_profiles
        msgs = [store.deserialize_cdr(data, c.msgtype)
                for c, _, data in reader.messages(connections=conns)]
    assert [o.durability.name.lower() for o in offered] == ['transient_local'], offered
    recorded = [(m.vector.x, m.vector.y, m.vector.z) for m in msgs]
    assert recorded == [tuple(float(v) for v in r) for _, r in changes]
