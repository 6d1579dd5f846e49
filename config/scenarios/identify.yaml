# The identification flight (DESIGN §8b; docs/your_stand.md): one axis at a time, then a hold.
# Fly it with a known stable controller (config/controller/pid.yaml or config/tuned/pid.yaml)
# and record /attitude, /esc_command, /attitude_setpoint; `python -m quad_identification BAG`
# fits the stand's twin from the recording. 60 s at 50 Hz:
#   [0, 2) s    level (motors spin up);
#   [2, 18) s   roll:  seeded pseudo-random 4-level sequence in [-20, +20] deg, a new value
#               every 0.4 s (steps of 13-40 deg give a spread of rates for the friction fit);
#   [18, 34) s  pitch: the same kind of sequence, another seed;
#   [34, 50) s  yaw:   the same;
#   [50, 60) s  hold level: the sensor noise is measured here.
# Setpoints stay within +-20 deg (a real stand's stops are at +-35 deg). The schedule has < 100
# setpoint changes, so the graph and the stand can be sent it ahead of time.
duration_s: 60.0
rate_hz: 50
setpoints_deg:
  roll: [[0, 0]]
  pitch: [[0, 0]]
  yaw: [[0, 0]]
excitation:
  - {axis: roll, kind: prbs, start_s: 2.0, duration_s: 16.0, amplitude_deg: 20.0, bit_s: 0.4,
     levels: 4, seed: 11}
  - {axis: pitch, kind: prbs, start_s: 18.0, duration_s: 16.0, amplitude_deg: 20.0, bit_s: 0.4,
     levels: 4, seed: 12}
  - {axis: yaw, kind: prbs, start_s: 34.0, duration_s: 16.0, amplitude_deg: 20.0, bit_s: 0.4,
     levels: 4, seed: 13}
plant:
  noise: true
  initial_attitude_deg: [0, 0, 0]
