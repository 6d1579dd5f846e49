# Hold level under a constant disturbance torque from t = 0 (training suite): a stand whose
# centre of mass is off the pivot. 0.05 N m roll, -0.03 N m pitch, 0.01 N m yaw; 10 s at 50 Hz.
duration_s: 10.0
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
    step_torque_pitch: -0.03
    step_torque_yaw: 0.01
