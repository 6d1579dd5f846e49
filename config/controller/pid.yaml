# PID baseline, tuned by hand on the stand model (test/test_pid_stand.py).
attitude_controller:
  ros__parameters: {variant: pid, roll.pid_kp: 0.8, roll.pid_ki: 0.3, roll.pid_kd: 0.12, pitch.pid_kp: 0.8,
    pitch.pid_ki: 0.3, pitch.pid_kd: 0.12, yaw.pid_kp: 0.8, yaw.pid_ki: 0.3, yaw.pid_kd: 0.15}
