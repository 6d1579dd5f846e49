# A tracking manoeuvre (training suite): sines on every axis, 12 s at 50 Hz, one setpoint per
# sample (batch evaluator only: far more than the 100 changes the graph is sent ahead).
#   roll  10 deg, period 4 s on [1, 9) s; pitch 10 deg, period 3 s on [1, 10) s;
#   yaw   20 deg, period 6 s on [1, 7) s; every axis ends its whole periods at 0.
duration_s: 12.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0]]
  pitch: [[0, 0]]
  yaw: [[0, 0]]
excitation:
  - {axis: roll, kind: sine, start_s: 1.0, duration_s: 8.0, amplitude_deg: 10.0, period_s: 4.0}
  - {axis: pitch, kind: sine, start_s: 1.0, duration_s: 9.0, amplitude_deg: 10.0, period_s: 3.0}
  - {axis: yaw, kind: sine, start_s: 1.0, duration_s: 6.0, amplitude_deg: 20.0, period_s: 6.0}
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
