"""The controller and plant_sim compile their numba kernels before they offer their services.

GIVEN an empty numba cache (a fresh clone: compiling the kernel takes minutes on two busy
cores) WHEN the controller's ~/reset service and /attitude subscription appear and a first
sample arrives THEN it answers that sample and a parameter request at once. Before, it came up
at once and then compiled inside the first /attitude callback, so it did not answer its
parameter services for that long and a fresh clone's `make demo` timed out.
"""
import os
import time

from conftest import spin_until
from rcl_interfaces.srv import GetParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool

from quad_attitude_control import interface as itf
from test_controller_node import NODE, Probe


def test_cold_start_compiles_before_the_node_offers_its_services(start_node, rclpy_node,
                                                                 tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'numba_cache'))
    start_node('quad_attitude_control', 'controller', '--ros-args', '-p',
               "gains_search_path:=''", env=env)
    p = Probe(rclpy_node)
    ready = spin_until(rclpy_node, lambda: p.reset_cli.service_is_ready() and
                       rclpy_node.count_subscribers(itf.ATTITUDE_TOPIC) > 0, 900.0)
    assert ready, 'the controller did not come up in 15 min'
    get = rclpy_node.create_client(GetParameters, f'{NODE}/get_parameters')
    assert spin_until(rclpy_node, get.service_is_ready, 10.0)
    p.send_attitude(roll=0.1)
    start = time.monotonic()
    assert spin_until(rclpy_node, lambda: len(p.esc) > 0, 10.0), 'no answer to the first sample'
    future = get.call_async(GetParameters.Request(names=['variant']))
    assert spin_until(rclpy_node, future.done, 10.0), 'parameter service blocked'
    assert time.monotonic() - start < 10.0
    assert future.result().values[0].string_value == 'pid'


def test_cold_plant_answers_pause_right_after_its_first_command(start_node, rclpy_node,
                                                                tmp_path):
    """
    GIVEN plant_sim in lockstep with an empty numba cache WHEN its ~/pause service is there and
    the first sample is answered THEN the plant steps and answers ~/pause at once (it compiled
    its step kernel inside that first command's callback before).
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'numba_cache'))
    start_node('quad_plant_sim', 'plant_sim', '--ros-args', '-p', 'mode:=lockstep', env=env)
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    samples = []
    rclpy_node.create_subscription(Imu, itf.ATTITUDE_TOPIC, samples.append, reliable)
    esc = rclpy_node.create_publisher(JointState, itf.ESC_TOPIC, reliable)
    pause = rclpy_node.create_client(SetBool, '/plant_sim/pause')
    assert spin_until(rclpy_node, lambda: pause.service_is_ready() and samples and
                      esc.get_subscription_count() > 0, 900.0), 'plant_sim did not come up'
    command = JointState(name=list(itf.ESC_NAMES), effort=[1500.0] * 4)
    command.header.stamp = samples[-1].header.stamp
    esc.publish(command)
    start = time.monotonic()
    assert spin_until(rclpy_node, lambda: len(samples) >= 2, 10.0), 'no second sample'
    future = pause.call_async(SetBool.Request(data=True))
    assert spin_until(rclpy_node, future.done, 10.0), '~/pause blocked'
    assert future.result().success and time.monotonic() - start < 10.0
