"""
The graph's topic contract: names, standard message types, QoS and conversions.

One place for what `plant_sim`, `serial_bridge`, the controller, the tuner and the report
exchange, so the controller cannot tell the simulator from the stand. Pure: no rclpy import,
so message classes and QoS profiles are built by the callers from the names below.

Names are relative (`attitude`, not `/attitude`), so `--ros-args -r __ns:=/stand2` moves a
node with all its topics and services under /stand2 and two stands run side by side; /clock
and /diagnostics stay absolute (use_sim_time reads /clock; diagnostic aggregators read
/diagnostics, each status names its node). `absolute()` gives the resolved name, e.g. for a bag.
In the default namespace the names below are the ones resolved.

Topics (QoS in brackets):
- /attitude: sensor_msgs/msg/Imu [sensor data: best effort, keep last 5]. orientation = the
  quaternion of roll, pitch, yaw (ZYX, REP 103); angular_velocity = the Euler rates (roll',
  pitch', yaw') [rad/s], the derivative of the published angles that the controller's e-dot
  takes; in the stand model of Eq. (15) they equal the body rates, a gyro's body rates (p, q,
  r) are not: serial_bridge converts the board's (body_to_euler_rates) and the boards convert
  the model's Euler rates into what their gyro reads (euler_to_body_rates);
  linear_acceleration_covariance[0] = -1 (not provided); header.stamp = sample time t_k.
- /attitude_setpoint: geometry_msgs/msg/Vector3Stamped [reliable, keep last 100; the schedule's
  publishers (setpoint_player, GraphSession) offer transient local]. vector.x, .y, .z = roll,
  pitch, yaw [rad]; takes effect at header.stamp (a zero stamp means now). The controller
  refuses non-finite ones and clamps roll/pitch to its envelope (setpoints.py). The schedule is
  sent ahead of time in one burst, so a reader that joins later (`ros2 bag record`, the live
  view) gets it only from a transient-local writer; the controller reads volatile, which
  matches both a transient-local writer and a volatile one (`ros2 topic pub`).
- /esc_command: sensor_msgs/msg/JointState [reliable, keep last 1]. name = esc1..esc4 (motor
  order of Eqs. 3-6), effort = pulse widths [us]; header.stamp = the /attitude stamp it answers.
  plant_sim and serial_bridge take it by name, and treat bad names or a value that is no pulse
  as a fault that stops the motors (command_check.py).
- /controller/state: sensor_msgs/msg/JointState [reliable, keep last 20000]. name = signal names
  (e.g. roll.kp) then esc1..esc4 [us], position = values; header.stamp = the /attitude stamp.
- /diagnostics: diagnostic_msgs/msg/DiagnosticArray [reliable, keep last 10].
- /clock: rosgraph_msgs/msg/Clock [reliable, keep last 1], lockstep simulated time. A
  namespaced graph remaps it on all its nodes (-r /clock:=/stand2/clock,
  quad_plant_sim.sim_graph.namespace_args), so two lockstep graphs keep their own time.
- /esc_applied: sensor_msgs/msg/JointState [reliable, keep last 10], serial_bridge only: what
  the board applied in each telemetry frame. name = esc1..esc4 then the flags armed, imu_ok,
  link_timeout, wd_tripped, hw_reset, killed, esc_cal, imu_cal; effort = the pulse widths [us]
  on the pins (spin-up ramp, kill and watchdogs included), then 0/1 per flag.
- /battery: sensor_msgs/msg/BatteryState [reliable, keep last 10], serial_bridge with battery
  sense: voltage [V] at 1 Hz; the controller's mixer uses it (supply.py).

When a command takes effect: the plant applies an /esc_command as soon as it arrives. In
lockstep that is the sample time t_k it answers (zero latency, as the batch evaluator); in real
time it is t_k plus the measured link latency. That latency is the only difference between the
two modes.
"""
import math

ATTITUDE_TOPIC = 'attitude'
SETPOINT_TOPIC = 'attitude_setpoint'
ESC_TOPIC = 'esc_command'
STATE_TOPIC = 'controller/state'
DIAGNOSTICS_TOPIC = '/diagnostics'
CLOCK_TOPIC = '/clock'
ESC_APPLIED_TOPIC = 'esc_applied'
BATTERY_TOPIC = 'battery'

ATTITUDE_TYPE = 'sensor_msgs/msg/Imu'
SETPOINT_TYPE = 'geometry_msgs/msg/Vector3Stamped'
ESC_TYPE = 'sensor_msgs/msg/JointState'
STATE_TYPE = 'sensor_msgs/msg/JointState'

ESC_NAMES = ('esc1', 'esc2', 'esc3', 'esc4')
# /esc_applied's names: the pulses, then the board's flags in bit order (1.0: set)
ESC_APPLIED_NAMES = ESC_NAMES + ('armed', 'imu_ok', 'link_timeout', 'wd_tripped', 'hw_reset',
                                 'killed', 'esc_cal', 'imu_cal')
AXES = ('roll', 'pitch', 'yaw')
FRAME_ID = 'stand'

# Depths: sensor data keeps the newest few; setpoints keep a schedule sent ahead of time.
ATTITUDE_QOS_DEPTH = 5
SETPOINT_QOS_DEPTH = 100
# Durability the schedule's publishers offer (rclpy DurabilityPolicy name); readers stay volatile.
SETPOINT_DURABILITY = 'transient_local'
ESC_QOS_DEPTH = 1
# Reliable histories of lockstep /attitude and /controller/state. A lockstep graph runs as fast
# as plant and controller exchange messages (~1000 samples/s); a reader that misses a sample is
# repaired after the writer's next heartbeat (~3 s in Fast DDS), so the history must outlast
# that, or a lagging recorder loses samples (measured: 204 gaps in 30 000 samples at 2 000).
STATE_QOS_DEPTH = 20000


def absolute(name, namespace='/'):
    """Return the resolved name of a topic of this contract in `namespace` ('/stand2')."""
    if name.startswith('/'):
        return name
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return f'{ns}/{name}'


def euler_to_quaternion(roll, pitch, yaw):
    """Return (x, y, z, w) of the ZYX (yaw-pitch-roll, REP 103) rotation; angles in rad."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def quaternion_to_euler(x, y, z, w):
    """Return (roll, pitch, yaw) [rad] of a quaternion, ZYX convention, yaw in (-pi, pi]."""
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    pitch = math.asin(s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def euler_to_body_rates(roll, pitch, droll, dpitch, dyaw):
    """
    Return the body rates (p, q, r) [rad/s] of Euler rates (ZYX) at (roll, pitch) [rad].

    p = roll' - sin(pitch) yaw', q = cos(roll) pitch' + sin(roll) cos(pitch) yaw',
    r = -sin(roll) pitch' + cos(roll) cos(pitch) yaw': what a gyro fixed to the stand reads.
    """
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    return (droll - sp * dyaw, cr * dpitch + sr * cp * dyaw, -sr * dpitch + cr * cp * dyaw)


def body_to_euler_rates(roll, pitch, p, q, r):
    """
    Return the Euler rates (roll', pitch', yaw') [rad/s] of body rates (p, q, r) (ZYX).

    The inverse of euler_to_body_rates (as the firmware's attitude filter integrates them);
    singular at pitch = +-90 deg, which a stand (stops at +-35 deg) never reaches: cos(pitch)
    is held at 1e-6 or more.
    """
    sr, cr = math.sin(roll), math.cos(roll)
    cp = max(1e-6, math.cos(pitch))
    s = q * sr + r * cr
    return (p + math.sin(pitch) / cp * s, q * cr - r * sr, s / cp)


def stamp_to_ns(stamp):
    """Return a builtin_interfaces/Time (or anything with sec, nanosec) as integer ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
