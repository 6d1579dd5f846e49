# Large steps (validation suite, config/suites/validation.yaml; never trained on): 25 deg roll
# and pitch, 60 deg yaw, each from level and back, one axis at a time, 20 s at 50 Hz. The stops
# are at 35 deg: a 25 deg step may overshoot by less than 9.5 deg (38 %).
#   roll +25 deg on [1, 4) s, -25 deg on [6, 9) s; pitch -25 deg on [10, 13) s;
#   yaw +60 deg on [13.5, 16.5) s.
duration_s: 20.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0], [1, 25], [4, 0], [6, -25], [9, 0]]
  pitch: [[0, 0], [10, -25], [13, 0]]
  yaw: [[0, 0], [13.5, 60], [16.5, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
