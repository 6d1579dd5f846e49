# The former default stand (sensor noise 3-20x the paper's): the reference of the noise
# calibration (python -m quad_experiments.calibration, docs/noise_calibration.md).
# Use it with `ros2 run quad_plant_sim plant_sim --ros-args --params-file
# config/plant_profiles/noisy.yaml` or `--plant-params config/plant_profiles/noisy.yaml`.
# Parameters of /plant_sim (the simulated 3-DoF stand). SI units and radians.
# Model constants marked Table 2 are the paper's; names, ranges and descriptions are declared
# once in src/quad_plant_sim/quad_plant_sim/params.py.
plant_sim:
  ros__parameters:
    mode: realtime            # realtime (wall clock, 50 Hz) or lockstep (publishes /clock)
    lockstep_retry_s: 0.05    # [s] republish /attitude when no command came (best effort)
    lockstep_timeout_s: 1.0   # [s] report a stall in /diagnostics after this long
    lockstep_clock_every: 10  # publish /clock every 10th lockstep step (stamps come in messages)
    model:
      ixx: 0.007  # [kg m^2] Inertia about x (roll), Table 2.
      iyy: 0.007  # [kg m^2] Inertia about y (pitch), Table 2.
      izz: 0.012  # [kg m^2] Inertia about z (yaw), Table 2.
      arm_length: 0.17  # [m] Arm length L, Table 2.
      mass: 0.68  # [kg] Mass m, Table 2 (enters with cg_height).
      thrust_constant: 1.34e-05  # [N s^2] Thrust constant b, Table 2.
      drag_constant: 5.8e-07  # [N m s^2] Drag constant d, Table 2.
      rotor_inertia: 5.6e-05  # [kg m^2] Rotor inertia J_r, Table 2.
      motor_torque_constant: 0.025  # [N m/A] Motor K_tm, Table 2.
      motor_back_emf_constant: 0.025  # [V s/rad] Motor K_em, Table 2.
      motor_resistance: 0.1  # [ohm] Motor winding R_m, Table 2.
      aero_drag_roll: 0.0005  # [N m s/rad] Aerodynamic drag torque coefficient K_r about x (M_aero = K_r w, Eq. 10).
      aero_drag_pitch: 0.0005  # [N m s/rad] Drag coefficient K_r about y.
      aero_drag_yaw: 0.0006  # [N m s/rad] Drag coefficient K_r about z.
      gravity: 9.81  # [m/s^2] Gravity.
    battery:
      voltage: 16.8  # [V] Battery voltage (4S full: 16.8 V).
    esc:
      min_us: 1000.0  # [us] ESC pulse width of zero duty.
      max_us: 2000.0  # [us] ESC pulse width of full duty.
    stand:
      viscous_friction_roll: 0.001  # [N m s/rad] Pivot viscous, x.
      viscous_friction_pitch: 0.001  # [N m s/rad] Pivot viscous, y.
      viscous_friction_yaw: 0.002  # [N m s/rad] Pivot viscous, z.
      coulomb_friction_roll: 0.002  # [N m] Pivot Coulomb, x.
      coulomb_friction_pitch: 0.002  # [N m] Pivot Coulomb, y.
      coulomb_friction_yaw: 0.003  # [N m] Pivot Coulomb, z.
      coulomb_smoothing_rate: 0.05  # [rad/s] Rate at which the smooth Coulomb term reaches 71 % of its magnitude.
      stop_angle: 0.6108652381980153  # [rad] Roll/pitch hard stops at +-this angle (35 deg).
      cg_height: 0.0  # [m] Centre of gravity above the pivot (0 = pivot at the CG, as in the paper).
    sensor:
      attitude_noise_std: 0.0035  # [rad] White noise on roll/pitch/yaw.
      rate_noise_std: 0.02  # [rad/s] White noise on the rates.
      attitude_bias_roll: 0.0  # [rad] Constant roll estimate bias.
      attitude_bias_pitch: 0.0  # [rad] Constant pitch estimate bias.
      attitude_bias_yaw: 0.0  # [rad] Constant yaw estimate bias.
      vibration_attitude: 1.5e-05  # [rad per rad/s] Attitude vibration noise std per unit mean rotor speed.
      vibration_rate: 0.0003  # [rad/s per rad/s] Rate vibration noise std per unit mean rotor speed.
      delay_samples: 1  # [samples] Samples of delay of the estimate (0-3; the Arduino link adds one).
      noise: true  # [bool] Noise and vibration on (1) or off (0, deterministic); bias and delay stay.
      seed: 0  # Seed of the sensor noise and the uncertainty draw.
    initial:
      roll: 0.0  # [rad] Initial roll.
      pitch: 0.0  # [rad] Initial pitch.
      yaw: 0.0  # [rad] Initial yaw.
    integration:
      substep_s: 0.001  # [s] RK4 step (1 kHz).
    rate_hz: 50.0  # [Hz] Sample rate of /attitude and of control steps.
    uncertainty:
      relative: 0.0  # Draw mass, inertias and motor constants uniformly within +-this fraction.
    disturbance:
      step_time_s: -1.0  # [s] Time of a torque step (<0: none).
      step_torque_roll: 0.0  # [N m] Torque step about x.
      step_torque_pitch: 0.0  # [N m] Torque step about y.
      step_torque_yaw: 0.0  # [N m] Torque step about z.
      gust_start_s: -1.0  # [s] Start of a 1-cos gust (<0: none).
      gust_duration_s: 1.0  # [s] Gust duration.
      gust_torque_roll: 0.0  # [N m] Gust peak torque about x.
      gust_torque_pitch: 0.0  # [N m] Gust peak torque about y.
      gust_torque_yaw: 0.0  # [N m] Gust peak torque about z.
