# Hold level for 20 s; a torque step hits at t = 5 s (0.05 N m roll, -0.05 N m pitch, 0.01 N m
# yaw, about 6 % of the roll authority at hover) and a 1-cos roll gust of 0.08 N m peak at 12 s
# lasting 1 s. Disturbance keys as `disturbance.*` in config/plant_sim.yaml [s, N m].
duration_s: 20.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0]]
  pitch: [[0, 0]]
  yaw: [[0, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
  disturbance:
    step_time_s: 5.0
    step_torque_roll: 0.05
    step_torque_pitch: -0.05
    step_torque_yaw: 0.01
    gust_start_s: 12.0
    gust_duration_s: 1.0
    gust_torque_roll: 0.08
