# GWO search bounds (DESIGN 7; loaded by quad_tuning.design). Per-axis gains: [low, high] for
# all axes, or {roll: [..], pitch: [..], yaw: [..]}; a single number pins the field. Torque units
# are N m (the controller output is the body torque, limited by <axis>.torque_limit).
variant: pid
gains:
  pid_kp: [0.0, 3.0]         # N m/rad
  pid_ki: [0.0, 3.0]         # N m/(rad s)
  pid_kd: [0.0, 0.5]         # N m s/rad (on the measured rate)
