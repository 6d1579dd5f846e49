"""A plain rclpy node that floods /attitude_setpoint with far-future setpoints (issue 23 item 10).

Once /attitude_setpoint has a reader and --delay seconds more have passed, it publishes --count
setpoints (reliable, keep last 100, as fast as it can), roll 0.1 rad, each stamped further in
the future than the one before (sec 2e9 - count + k: days ahead of any clock the test runs),
so none is ever due; it prints `published N` and keeps spinning until it is stopped, so the
reliable reader can finish.
"""
import argparse
import time

from geometry_msgs.msg import Vector3Stamped
import rclpy
from rclpy.qos import QoSProfile, QoSReliabilityPolicy


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--count', type=int, default=20000)
    parser.add_argument('--delay', type=float, default=1.0)
    parser.add_argument('--topic', default='attitude_setpoint')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('setpoint_flood')
    pub = node.create_publisher(Vector3Stamped, args.topic, QoSProfile(
        depth=100, reliability=QoSReliabilityPolicy.RELIABLE))
    while not pub.get_subscription_count():
        rclpy.spin_once(node, timeout_sec=0.05)
    end = time.monotonic() + args.delay
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    msg = Vector3Stamped()
    msg.vector.x = 0.1
    for k in range(args.count):
        msg.header.stamp.sec = 2_000_000_000 - args.count + k
        pub.publish(msg)
    print(f'published {args.count}', flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    node.destroy_node()


if __name__ == '__main__':
    main()
