"""
setpoint_player starts its schedule only once the attitude controller reads it.

Issue 26 follow-up: the player sends its whole schedule in one burst; its writer is transient
local (a late `ros2 bag record` gets the schedule), the controller reads volatile (it gets only
what is sent after it matched). In the identification flight of docs/your_stand.md the recorder
matched first over UDP discovery, the player (then: start on 1 matched reader) started, and the
controller, matched a moment later, missed the whole schedule: the stand held level through a
"clean" identification flight.

GIVEN a recorder-like reader (a plain rclpy subscriber, transient local, as `ros2 bag record`
asks of a transient-local writer) matched to /attitude_setpoint and setpoint_player started
with its defaults WHEN the real controller starts seconds later THEN the controller holds the
whole schedule (its setpoint counters in /diagnostics: every breakpoint queued, none refused)
and the recorder has it too; the player said what it waited for. With no controller at all, a
player given `wait_timeout_s` gives up with status 4 and names the node it waited for.
"""
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from quad_attitude_control import interface as itf
from quad_scenarios.scenario import load_scenario
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import spin_until

SETPOINT = itf.absolute(itf.SETPOINT_TOPIC)
RECORDER_QOS = QoSProfile(depth=itf.SETPOINT_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _controller_counts(rclpy_node):
    """Subscribe to /diagnostics; return the dict the controller's last status fills in."""
    counts = {}

    def on_diag(msg):
        for status in msg.status:
            if status.name == 'attitude_controller':
                counts.update({kv.key: kv.value for kv in status.values})
    rclpy_node.create_subscription(DiagnosticArray, itf.DIAGNOSTICS_TOPIC, on_diag, 10)
    return counts


def test_the_controller_gets_the_schedule_when_a_recorder_matched_first(
        start_node, rclpy_node):
    changes = load_scenario('pulse').setpoint_changes()
    recorded = []
    rclpy_node.create_subscription(Vector3Stamped, SETPOINT, recorded.append, RECORDER_QOS)
    # Stamps 60 s ahead: no breakpoint is due while the controller has no /attitude (a queued
    # setpoint is counted until a sample consumes it).
    player = start_node('quad_scenarios', 'setpoint_player', '--ros-args',
                        '-p', 'scenario:=pulse', '-p', 'start_delay_s:=60.0')
    assert spin_until(rclpy_node, lambda: rclpy_node.count_publishers(SETPOINT) > 0, 30.0), \
        player.log()
    spin_until(rclpy_node, lambda: False, timeout=4.0)   # the recorder alone is matched
    counts = _controller_counts(rclpy_node)
    controller = start_node('quad_attitude_control', 'controller')
    assert spin_until(rclpy_node, lambda: 'setpoints_queued' in counts, 60.0), controller.log()
    spin_until(rclpy_node, lambda: counts['setpoints_queued'] == str(len(changes)), 10.0)
    assert counts['setpoints_queued'] == str(len(changes)), (counts, player.log())
    assert counts['setpoints_refused'] == '0', counts
    assert spin_until(rclpy_node, lambda: len(recorded) == len(changes), 10.0), len(recorded)
    assert [(m.vector.x, m.vector.y, m.vector.z) for m in recorded] == \
        [tuple(float(v) for v in r) for _, r in changes]
    log = player.log()
    assert 'waiting for a reader of /attitude_setpoint from /attitude_controller' in log, log
    assert '/attitude_controller' in log.split('playing scenario')[1], log


def test_a_player_whose_controller_never_comes_says_what_it_waited_for(start_node, rclpy_node):
    recorded = []
    rclpy_node.create_subscription(Vector3Stamped, SETPOINT, recorded.append, RECORDER_QOS)
    # 10 s: the player's discovery of the probe's reader took more than 3 s in the parallel
    # pass of clean clone cc29 (2026-12-21: "readers now: 0 matched" when it gave up at 3 s)
    player = start_node('quad_scenarios', 'setpoint_player', '--ros-args',
                        '-p', 'scenario:=pulse', '-p', 'wait_timeout_s:=10.0')
    assert spin_until(rclpy_node, lambda: not player.alive(), 40.0), player.log()
    log = player.log()
    assert player.proc.returncode == 4, log
    assert 'gave up after 10 s' in log and '/attitude_controller' in log, log
    assert rclpy_node.get_name() in log, log          # the reader it did see
    assert not recorded                               # nothing was played
