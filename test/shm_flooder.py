"""
A plain rclpy node that publishes std_msgs/String on /shm_flood as fast as it can.

Killed with SIGKILL, it may die inside a write to a reader's Fast DDS shared-memory port, with
that port's lock held: every other process writing to that reader then blocks on the lock for
its timeout (~1 s), test_controller_safety.py's reproduction of the plant-kill outliers of
issue 23. It prints `flooding` once its publisher exists.
"""
import rclpy
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from std_msgs.msg import String


def main():
    """Publish until killed."""
    rclpy.init()
    node = rclpy.create_node('shm_flooder')
    pub = node.create_publisher(
        String, '/shm_flood', QoSProfile(depth=1, reliability=QoSReliabilityPolicy.BEST_EFFORT))
    msg = String(data='x' * 64)
    print('flooding', flush=True)
    while True:
        pub.publish(msg)


if __name__ == '__main__':
    main()
