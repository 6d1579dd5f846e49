"""
The stand's noise profiles in a real plant_sim process (issue 14 section 2).

GIVEN plant_sim started with --params-file config/plant_sim.yaml (the calibrated default) or
config/plant_profiles/noisy.yaml (the former level) and no controller (rotors stopped: no
vibration) WHEN /attitude is recorded for ~1.5 s THEN the roll estimate's spread is the file's
white attitude noise: the noisy profile's is 10 times the default's.
"""
import sys
import time

from conftest import ROOT, spin_until
import numpy as np
import pytest


def roll_std(start_node, rclpy_node, plant_file):
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu
    sys.path.insert(0, str(ROOT / 'src' / 'quad_attitude_control'))
    from quad_attitude_control import interface, wire
    roll = []

    def on_attitude(data):
        roll.append(interface.quaternion_to_euler(*wire.read_imu(data)[1])[0])

    sub = rclpy_node.create_subscription(Imu, '/attitude', on_attitude, qos_profile_sensor_data,
                                         raw=True)
    plant = start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file',
                       str(plant_file), '-p', 'mode:=realtime')
    try:
        assert spin_until(rclpy_node, lambda: len(roll) >= 75, timeout=30.0), plant.log()
    finally:
        rclpy_node.destroy_subscription(sub)
        plant.stop()
    time.sleep(0.5)          # the next plant's samples only
    return float(np.std(roll[5:]))


def test_noisy_profile_is_ten_times_the_calibrated_default(start_node, rclpy_node):
    default = roll_std(start_node, rclpy_node, ROOT / 'config' / 'plant_sim.yaml')
    noisy = roll_std(start_node, rclpy_node, ROOT / 'config' / 'plant_profiles' / 'noisy.yaml')
    assert default == pytest.approx(0.00035, rel=0.3)      # sensor.attitude_noise_std [rad]
    assert noisy == pytest.approx(0.0035, rel=0.3)
