# `pulse` on a perturbed stand: mass, inertias and motor constants drawn uniformly within
# +-10 % (uncertainty.relative, from the sensor seed), so a tuned set is also scored on a stand
# that is not exactly the model it was tuned on.
duration_s: 30.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0], [2, 15], [8, 0], [12, -15], [18, 0], [22, 15], [26, 0]]
  pitch: [[0, 0], [4, 15], [10, 0], [14, -15], [20, 0], [24, 15], [28, 0]]
  yaw: [[0, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
  uncertainty: 0.1
