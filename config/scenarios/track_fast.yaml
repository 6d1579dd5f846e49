# A faster tracking manoeuvre (validation suite; never trained on): 8 deg roll sine of period
# 2 s and 30 deg yaw sine of period 3 s together on [1, 7) s, then a hold; 10 s at 50 Hz.
duration_s: 10.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0]]
  pitch: [[0, 0]]
  yaw: [[0, 0]]
excitation:
  - {axis: roll, kind: sine, start_s: 1.0, duration_s: 6.0, amplitude_deg: 8.0, period_s: 2.0}
  - {axis: yaw, kind: sine, start_s: 1.0, duration_s: 6.0, amplitude_deg: 30.0, period_s: 3.0}
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
