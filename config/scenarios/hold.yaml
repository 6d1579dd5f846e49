# Hold level for 20 s from a tilted start (regulation): roll +10 deg, pitch -10 deg at t = 0.
duration_s: 20.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0]]
  pitch: [[0, 0]]
  yaw: [[0, 0]]
plant:
  noise: true
  initial_attitude_deg: [10, -10, 0]
