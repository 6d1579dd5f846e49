# Large steps (validation suite, config/suites/validation.yaml; never trained on): 25 deg roll
# and pitch, 60 deg yaw, one axis at a time, 18 s at 50 Hz.
#   roll +25 deg on [1, 4) s, -25 deg on [4, 7) s (a 50 deg reversal); pitch -25 on [8, 11) s;
#   yaw +60 deg on [12, 15) s.
duration_s: 18.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0], [1, 25], [4, -25], [7, 0]]
  pitch: [[0, 0], [8, -25], [11, 0]]
  yaw: [[0, 0], [12, 60], [15, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
