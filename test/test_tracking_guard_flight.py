"""
setpoint_player's tracking guard stops a flight whose attitude does not follow the setpoints.

GIVEN setpoint_player (a real process) flying `pulse` with a 5 deg guard bound, and the test
offering /serial_bridge/arm (std_srvs/SetBool) as the bridge does WHEN the test publishes a
level /attitude at 50 Hz (the stand ignores the 20 deg pulse) THEN the player says why, calls
arm with false, stops publishing and exits with status 3.
"""
import time

from geometry_msgs.msg import Vector3Stamped
from quad_attitude_control import interface as itf
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu
from std_srvs.srv import SetBool

from conftest import spin_until


def test_lost_tracking_stops_the_flight(start_node, rclpy_node):
    calls = []

    def on_arm(request, response):
        calls.append(request.data)
        response.success = True
        return response
    rclpy_node.create_service(SetBool, '/serial_bridge/arm', on_arm)
    pub = rclpy_node.create_publisher(Imu, itf.absolute(itf.ATTITUDE_TOPIC),
                                      qos_profile_sensor_data)
    rclpy_node.create_subscription(                         # the player waits for a reader
        Vector3Stamped, itf.absolute(itf.SETPOINT_TOPIC), lambda m: None, 100)
    player = start_node('quad_scenarios', 'setpoint_player', '--ros-args', '-p',
                        'scenario:=pulse', '-p', 'start_delay_s:=0.2', '-p',
                        'guard_bound_deg:=5.0', '-p', f'wait_for_nodes:=/{rclpy_node.get_name()}')
    msg = Imu()
    msg.header.frame_id = itf.FRAME_ID
    msg.orientation.w = 1.0
    deadline = time.monotonic() + 90
    while player.alive() and time.monotonic() < deadline:
        now = rclpy_node.get_clock().now().nanoseconds
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 10 ** 9)
        pub.publish(msg)
        spin_until(rclpy_node, lambda: False, timeout=0.02)
    spin_until(rclpy_node, lambda: bool(calls), timeout=2.0)
    assert not player.alive(), player.log()
    assert player.proc.returncode == 3, player.log()
    assert 'tracking lost' in player.log() and 'flight stopped' in player.log()
    assert calls == [False]
