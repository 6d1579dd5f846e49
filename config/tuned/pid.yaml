# Tuned by GWO (30 runs x 30 agents x 60 iterations, seed 1, protocol robust) on pulse: best J = 27.4762 deg s (refinement of start 1).
# Produced by: python -m quad_tuning.tune --variant all --out config/tuned
attitude_controller:
  ros__parameters: {variant: pid, roll.pid_kp: 1.191302794106481, pitch.pid_kp: 1.1983756105745538, yaw.pid_kp: 0.5009308498897854,
    roll.pid_ki: 0.0, pitch.pid_ki: 0.0, yaw.pid_ki: 0.0, roll.pid_kd: 0.14744778358499724, pitch.pid_kd: 0.1480658751798831,
    yaw.pid_kd: 0.01171875}
