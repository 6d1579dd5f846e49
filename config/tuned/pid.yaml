# Tuned by GWO (30 runs x 30 agents x 100 iterations, seed 1) on pulse: best J = 62.9179 deg s (run 23).
# Produced by: python -m quad_tuning.tune --variant all --out results/tuning/protocol2
attitude_controller:
  ros__parameters: {variant: pid, roll.pid_kp: 1.2165008223550153, pitch.pid_kp: 1.1304365121890365,
    yaw.pid_kp: 0.19110813303157057, roll.pid_ki: 0.0, pitch.pid_ki: 0.0042707230648924704, yaw.pid_ki: 0.01768768344951233,
    roll.pid_kd: 0.14567211971334282, pitch.pid_kd: 0.13387900540745915, yaw.pid_kd: 0.011738858166624325}
