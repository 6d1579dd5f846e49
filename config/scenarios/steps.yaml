# Steps of both signs on each axis (training suite, config/suites/train.yaml): 16 s at 50 Hz.
#   roll  +15 deg on [0.5, 2.5) s, -15 deg on [4.5, 6.5) s;
#   pitch +15 deg on [1.5, 3.5) s, -15 deg on [5.5, 7.5) s (overlapping roll: coupled axes);
#   yaw   +30 deg on [8, 10) s, -30 deg on [12, 14) s (roll and pitch level).
duration_s: 16.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0], [0.5, 15], [2.5, 0], [4.5, -15], [6.5, 0]]
  pitch: [[0, 0], [1.5, 15], [3.5, 0], [5.5, -15], [7.5, 0]]
  yaw: [[0, 0], [8, 30], [10, 0], [12, -30], [14, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
