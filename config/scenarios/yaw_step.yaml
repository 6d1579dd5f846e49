# A yaw step and back with roll and pitch held level: yaw +30 deg on [2, 10) s, then 0 again.
# One of the scenarios the tuner can train on beside `pulse` (python -m quad_tuning.tune
# --scenario pulse,yaw_step,disturbance_step,perturbed): pulse holds yaw at 0 only.
duration_s: 15.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0]]
  pitch: [[0, 0]]
  yaw: [[0, 0], [2, 30], [10, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
