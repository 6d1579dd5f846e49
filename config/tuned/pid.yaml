# Tuned by GWO (4 runs x 30 agents x 60 iterations, seed 1, protocol robust) on suite train (bd7e35e87fe0): best J = 333.9751 deg s (refinement of start 1).
# Produced by: python -m quad_tuning.tune --variant all --runs 4 --out config/tuned
attitude_controller:
  ros__parameters: {variant: pid, roll.pid_kp: 0.48604262412503196, pitch.pid_kp: 0.4772129145780113,
    yaw.pid_kp: 0.7062196205682918, roll.pid_ki: 0.17079186647145284, pitch.pid_ki: 0.11018324889862591,
    yaw.pid_ki: 0.030950653479123267, roll.pid_kd: 0.08965061309693254, pitch.pid_kd: 0.08823543134214328,
    yaw.pid_kd: 0.13902465301678643}
