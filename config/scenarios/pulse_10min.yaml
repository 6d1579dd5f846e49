# Ten minutes of the `pulse` cycle (config/scenarios/pulse.yaml) repeated: 20 cycles of 30 s.
# The long-run check of the adaptive variants (DESIGN [I-7]): their gains must settle and the
# per-cycle IAE of the last cycle must stay within 10 % of the first.
description: pulse repeated 20 times (600 s); per-cycle IAE and adaptive gains over 10 minutes
duration_s: 600.0
rate_hz: 50
period_s: 30.0
setpoints_deg:
  roll: [[0, 0], [2, 15], [8, 0], [12, -15], [18, 0], [22, 15], [26, 0]]
  pitch: [[0, 0], [4, 15], [10, 0], [14, -15], [20, 0], [24, 15], [28, 0]]
  yaw: [[0, 0]]
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
