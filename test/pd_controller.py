"""
A small plain-rclpy PD attitude controller for graph tests of plant_sim (not the product law).

Run as a script (`python test/pd_controller.py [--ros-args -p use_sim_time:=true]`): answers
every /attitude with an /esc_command stamped with the attitude's stamp, tracking
/attitude_setpoint (each setpoint takes effect at its header stamp). `pd_esc` is the law, pure,
so tests can re-simulate the loop offline with the stand model.
"""
import sys

import numpy as np

HOVER_US = 1542.16       # equal command of m g thrust for the Table 2 stand (hover_esc_us)
KP_US = np.array([220.0, 220.0, 150.0])     # [us/rad]
KD_US = np.array([30.0, 30.0, 40.0])        # [us/(rad/s)]


def pd_esc(att, rates, setpoint):
    """Return esc_us[4] for attitude, rates and setpoint [rad] ('+' mixing of Eqs. 4-6)."""
    e = np.asarray(setpoint) - np.asarray(att)
    e[2] = (e[2] + np.pi) % (2 * np.pi) - np.pi
    u = KP_US * e - KD_US * np.asarray(rates)
    ur, up, uy = np.clip(u, -300.0, 300.0)
    esc = HOVER_US + np.array([-up + uy, -ur - uy, up + uy, ur - uy])
    return np.clip(esc, 1000.0, 2000.0)


def main():
    """Run the PD controller node until interrupted."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu, JointState
    from geometry_msgs.msg import Vector3Stamped
    sys.path.insert(0, str(__import__('pathlib').Path(__file__).resolve().parents[1] / 'src'
                           / 'quad_attitude_control'))
    from quad_attitude_control import interface

    rclpy.init(args=sys.argv)
    node = rclpy.create_node('attitude_controller')
    pub = node.create_publisher(JointState, interface.ESC_TOPIC,
                                QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
    schedule = []            # (stamp_ns, r[3]) sorted
    current = np.zeros(3)
    out = JointState(name=list(interface.ESC_NAMES))

    def on_setpoint(msg):
        schedule.append((interface.stamp_to_ns(msg.header.stamp),
                         np.array([msg.vector.x, msg.vector.y, msg.vector.z])))
        schedule.sort(key=lambda s: s[0])

    def on_attitude(msg):
        stamp = interface.stamp_to_ns(msg.header.stamp)
        while schedule and schedule[0][0] <= stamp:
            current[:] = schedule.pop(0)[1]
        q = msg.orientation
        att = interface.quaternion_to_euler(q.x, q.y, q.z, q.w)
        av = msg.angular_velocity
        out.header.stamp = msg.header.stamp
        out.effort = [float(v) for v in pd_esc(att, (av.x, av.y, av.z), current)]
        pub.publish(out)

    node.create_subscription(Imu, interface.ATTITUDE_TOPIC, on_attitude, qos_profile_sensor_data)
    node.create_subscription(Vector3Stamped, interface.SETPOINT_TOPIC, on_setpoint,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    from rclpy.experimental import EventsExecutor
    executor = EventsExecutor()      # spin_once in a loop: its spin() stops firing (Jazzy wheel)
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
