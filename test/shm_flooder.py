"""
A plain rclpy node that publishes std_msgs/String on /shm_flood as fast as it can.

Each message starts with its process id. Killed with SIGKILL, it may die inside a write to a
reader. Over Fast DDS shared memory (the LOCALHOST discovery range) that left the reader's port
locked: every other process writing to that reader then blocked on the lock for its timeout
(~1 s), the plant-kill outliers of issue 23. test_controller_safety.py kills it to show that
the project's loopback UDP transport has no such lock. It prints `flooding` once its publisher
exists.
"""
import os

import rclpy
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from std_msgs.msg import String


def main():
    """Publish until killed."""
    rclpy.init()
    node = rclpy.create_node('shm_flooder')
    pub = node.create_publisher(
        String, '/shm_flood', QoSProfile(depth=1, reliability=QoSReliabilityPolicy.BEST_EFFORT))
    msg = String(data=f'{os.getpid()} ' + 'x' * 64)
    print('flooding', flush=True)
    while True:
        pub.publish(msg)


if __name__ == '__main__':
    main()
