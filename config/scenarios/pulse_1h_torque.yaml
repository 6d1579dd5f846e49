# `pulse_10min_torque` for one hour: 120 cycles of `pulse` under a constant 0.05 N m roll
# torque from t = 0 (a centre of mass off the pivot). The 1 h anti-windup check (issue 22):
# the per-cycle IAE of the last cycle within 10 % of the first (test_longrun.py, ~5 s of CPU
# per variant: python -m quad_tuning.longrun --variant V --params config/tuned/V.yaml
# --scenario pulse_1h_torque).
description: pulse repeated 120 times (3600 s) under a constant 0.05 N m roll torque
duration_s: 3600.0
rate_hz: 50
period_s: 30.0
setpoints_deg:
  roll: [[0, 0], [2, 15], [8, 0], [12, -15], [18, 0], [22, 15], [26, 0]]
  pitch: [[0, 0], [4, 15], [10, 0], [14, -15], [20, 0], [24, 15], [28, 0]]
  yaw: [[0, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
  disturbance:
    step_time_s: 0.0
    step_torque_roll: 0.05
