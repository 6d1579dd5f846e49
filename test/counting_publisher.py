"""A plain rclpy node, written without any project helper, publishing a known message count.

Once every one of its publishers has a subscriber (with --wait-subscribers; else at once) and
--delay seconds more have passed, it publishes --count messages at --rate Hz on each of
/plain/imu (sensor_msgs/Imu, best effort, keep last 5), /plain/joints (sensor_msgs/JointState,
reliable, keep last 1) and /plain/text (std_msgs/String, reliable, transient local, keep last 10).
Message k (1-based) carries k: header.stamp.sec = k on the stamped ones, data = 'msg k' on the
string. The JointState goes out as the bytes of rclpy's serialize_message, as the project's nodes
publish theirs: that buffer ends with 8 bytes of padding past the message (empty sequences). It prints `published N` and keeps spinning until it is stopped, so reliable readers can
finish.
"""
import argparse
import time

import rclpy
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--count', type=int, default=100)
    parser.add_argument('--rate', type=float, default=50.0)
    parser.add_argument('--delay', type=float, default=3.0)
    parser.add_argument('--wait-subscribers', action='store_true')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('counting_publisher')
    imu_pub = node.create_publisher(
        Imu, '/plain/imu', QoSProfile(depth=5, reliability=QoSReliabilityPolicy.BEST_EFFORT))
    joints_pub = node.create_publisher(JointState, '/plain/joints', QoSProfile(depth=1))
    text_pub = node.create_publisher(String, '/plain/text', QoSProfile(
        depth=10, durability=QoSDurabilityPolicy.TRANSIENT_LOCAL))
    pubs = (imu_pub, joints_pub, text_pub)
    while args.wait_subscribers and not all(p.get_subscription_count() for p in pubs):
        rclpy.spin_once(node, timeout_sec=0.05)
    print('subscribed', flush=True)
    end = time.monotonic() + args.delay
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    start = time.monotonic()
    for k in range(1, args.count + 1):
        while time.monotonic() < start + (k - 1) / args.rate:
            time.sleep(0.001)
        imu = Imu()
        imu.header.stamp.sec = k
        imu.orientation.w = 1.0
        imu_pub.publish(imu)
        joints = JointState(name=['esc1', 'esc2'], effort=[1000.0 + k, 2000.0 - k])
        joints.header.stamp.sec = k
        joints_pub.publish(serialize_message(joints))
        text_pub.publish(String(data=f'msg {k}'))
    print(f'published {args.count}', flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
