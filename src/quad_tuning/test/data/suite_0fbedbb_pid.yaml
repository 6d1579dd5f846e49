# Tuned by GWO (4 runs x 30 agents x 60 iterations, seed 1, protocol robust) on suite train (bd7e35e87fe0): best J = 313.5482 deg s (refinement of start 2).
# Produced by: python -m quad_tuning.tune --variant pid --runs 4 --out config/tuned
attitude_controller:
  ros__parameters: {variant: pid, roll.pid_kp: 0.48698742564300135, pitch.pid_kp: 0.46780566128947315,
    yaw.pid_kp: 0.6958228987887848, roll.pid_ki: 1.2024453171264278, pitch.pid_ki: 0.19312806691072365,
    yaw.pid_ki: 0.2001399045695898, roll.pid_kd: 0.08593109481844882, pitch.pid_kd: 0.0851629397260099,
    yaw.pid_kd: 0.13719840290414118}
