# `pulse_10min` (20 cycles of `pulse`, 600 s) on a stand whose centre of mass is off the pivot:
# a constant 0.05 N m roll torque from t = 0 (about 10 % of the roll torque limit). The
# anti-windup check (DESIGN §7, issue 22): every variant must hold it without growth, the
# per-cycle IAE of the last cycle within 10 % of the first. Disturbance keys as
# `disturbance.*` in config/plant_sim.yaml [s, N m].
description: pulse repeated 20 times (600 s) under a constant 0.05 N m roll torque
duration_s: 600.0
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
