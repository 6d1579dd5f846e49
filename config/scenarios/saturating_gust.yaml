# Hold level for 30 s under the constant 0.05 N m roll torque of `pulse_10min_torque`, and a
# 1-cos roll gust of 1.0 N m peak over 6 s from t = 5 s: more than the roll torque limit
# (0.5 N m) and than the ESC range can make at hover (0.92 N m), so the stand is pushed onto
# its +35 deg stop with the actuators saturated for seconds. The anti-windup check: after the
# gust the stand returns without a windup overshoot (test_longrun.py). Disturbance keys as
# `disturbance.*` in config/plant_sim.yaml [s, N m].
description: hold under a constant 0.05 N m roll torque; a 1 N m roll gust saturates the actuators
duration_s: 30.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0]]
  pitch: [[0, 0]]
  yaw: [[0, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
  disturbance:
    step_time_s: 0.0
    step_torque_roll: 0.05
    gust_start_s: 5.0
    gust_duration_s: 6.0
    gust_torque_roll: 1.0
