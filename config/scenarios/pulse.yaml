# The paper's pulse-tracking scenario (Section 4, Fig. 7, Table 5): 30 s at 50 Hz.
# Setpoints are piecewise constant: each axis lists [t_s, value_deg] breakpoints; a value holds
# from its time until the next breakpoint. Roll and pitch follow rectangular pulses of 15 deg:
#   roll  +15 deg on [2, 8) s, -15 deg on [12, 18) s, +15 deg on [22, 26) s, else 0;
#   pitch +15 deg on [4, 10) s, -15 deg on [14, 20) s, +15 deg on [24, 28) s, else 0;
#   yaw held at 0.
duration_s: 30.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0], [2, 15], [8, 0], [12, -15], [18, 0], [22, 15], [26, 0]]
  pitch: [[0, 0], [4, 15], [10, 0], [14, -15], [20, 0], [24, 15], [28, 0]]
  yaw: [[0, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
