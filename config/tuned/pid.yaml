# Tuned by GWO (4 runs x 30 agents x 60 iterations, seed 1, protocol robust) on suite train (bd7e35e87fe0): best J = 288.8028 deg s (run 0).
# Produced by: python -m quad_tuning.tune --variant pid --runs 4 --out config/tuned
attitude_controller:
  ros__parameters: {variant: pid, roll.pid_kp: 0.44782606670382646, pitch.pid_kp: 0.4407801714324295,
    yaw.pid_kp: 0.6699654749081354, roll.pid_ki: 0.883628310400665, pitch.pid_ki: 1.3627473781331405,
    yaw.pid_ki: 0.4748917557307039, roll.pid_kd: 0.08250835709253247, pitch.pid_kd: 0.08510177242615413,
    yaw.pid_kd: 0.13943758622007313}
