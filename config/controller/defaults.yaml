# Every /attitude_controller parameter at its default (from params.py).
attitude_controller:
  ros__parameters:
    variant: pid
    rate_hz: 50.0
    base_thrust_n: 6.670800000000001
    arm_length_m: 0.17
    thrust_coeff: 1.34e-05
    drag_coeff: 5.8e-07
    motor_k_tm: 0.025
    motor_k_em: 0.025
    motor_r_m: 0.1
    battery_v: 16.8
    esc_duty0_us: 1000.0
    esc_duty1_us: 2000.0
    esc_min_us: 1000.0
    esc_max_us: 2000.0
    esc_stop_us: 1000.0
    bumpless_tau_s: 0.3
    nl_linear_zone: 0.001
    watchdog_s: 0.1
    lambda_mode: fuzzy
    roll.kp: 1.7
    roll.kd: 2.1
    roll.k1: 3.4
    roll.k2: 0.51
    roll.k3: 1.3
    roll.mu: 1.2
    roll.lam: 0.8
    roll.k11: 2.9
    roll.k12: 0.04
    roll.alpha1: 2.7
    roll.beta1: 5.8
    roll.k21: 0.4
    roll.k22: 0.01
    roll.alpha2: 0.1
    roll.beta2: 0.2
    roll.k31: 1.4
    roll.k32: 0.03
    roll.alpha3: 0.8
    roll.beta3: 1.2
    roll.gamma_p: 17.2
    roll.gamma_d: 0.1
    roll.lambda_s: 8.0
    roll.adapt_sign: 1.0
    roll.kp_min: 0.0
    roll.kp_max: 50.0
    roll.kd_min: 0.0
    roll.kd_max: 50.0
    roll.consequent_halfwidth: 0.05
    roll.torque_limit: 0.5
    roll.d_filter_hz: 10.0
    roll.setpoint_rate_max: 3.0
    roll.pid_kp: 0.8
    roll.pid_ki: 0.3
    roll.pid_kd: 0.12
    roll.pid_d_filter_hz: 20.0
    roll.pid_i_limit: 0.2
    roll.sigma_p: 0.1
    roll.sigma_d: 0.1
    roll.adapt_deadzone: 0.0
    roll.lambda_small: 12.0
    roll.lambda_medium: 8.0
    roll.lambda_large: 4.0
    roll.lambda_tau_s: 0.2
    roll.mf_v1_centers: [-1.0, -0.61, -0.31, 0.0, 0.31, 0.62, 1.0]
    roll.mf_v1_sigma_upper: [0.18, 0.16, 0.15, 0.16, 0.16, 0.16, 0.17]
    roll.mf_v1_sigma_lower: [0.09, 0.08, 0.075, 0.08, 0.08, 0.08, 0.085]
    roll.mf_v2_centers: [-1.0, -0.64, -0.35, 0.0, 0.34, 0.63, 1.0]
    roll.mf_v2_sigma_upper: [0.17, 0.16, 0.15, 0.16, 0.15, 0.17, 0.16]
    roll.mf_v2_sigma_lower: [0.085, 0.08, 0.075, 0.08, 0.075, 0.085, 0.08]
    pitch.kp: 5.8
    pitch.kd: 2.9
    pitch.k1: 8.1
    pitch.k2: 1.12
    pitch.k3: 1.9
    pitch.mu: 1.1
    pitch.lam: 0.9
    pitch.k11: 2.9
    pitch.k12: 0.04
    pitch.alpha1: 2.7
    pitch.beta1: 5.8
    pitch.k21: 0.4
    pitch.k22: 0.01
    pitch.alpha2: 0.1
    pitch.beta2: 0.2
    pitch.k31: 1.4
    pitch.k32: 0.03
    pitch.alpha3: 0.8
    pitch.beta3: 1.2
    pitch.gamma_p: 25.1
    pitch.gamma_d: 0.7
    pitch.lambda_s: 6.0
    pitch.adapt_sign: 1.0
    pitch.kp_min: 0.0
    pitch.kp_max: 50.0
    pitch.kd_min: 0.0
    pitch.kd_max: 50.0
    pitch.consequent_halfwidth: 0.05
    pitch.torque_limit: 0.5
    pitch.d_filter_hz: 10.0
    pitch.setpoint_rate_max: 3.0
    pitch.pid_kp: 0.8
    pitch.pid_ki: 0.3
    pitch.pid_kd: 0.12
    pitch.pid_d_filter_hz: 20.0
    pitch.pid_i_limit: 0.2
    pitch.sigma_p: 0.1
    pitch.sigma_d: 0.1
    pitch.adapt_deadzone: 0.0
    pitch.lambda_small: 9.0
    pitch.lambda_medium: 6.0
    pitch.lambda_large: 3.0
    pitch.lambda_tau_s: 0.2
    pitch.mf_v1_centers: [-1.0, -0.61, -0.31, 0.0, 0.31, 0.62, 1.0]
    pitch.mf_v1_sigma_upper: [0.18, 0.16, 0.15, 0.16, 0.16, 0.16, 0.17]
    pitch.mf_v1_sigma_lower: [0.09, 0.08, 0.075, 0.08, 0.08, 0.08, 0.085]
    pitch.mf_v2_centers: [-1.0, -0.64, -0.35, 0.0, 0.34, 0.63, 1.0]
    pitch.mf_v2_sigma_upper: [0.17, 0.16, 0.15, 0.16, 0.15, 0.17, 0.16]
    pitch.mf_v2_sigma_lower: [0.085, 0.08, 0.075, 0.08, 0.075, 0.085, 0.08]
    yaw.kp: 1.8
    yaw.kd: 2.4
    yaw.k1: 12.7
    yaw.k2: 0.08
    yaw.k3: 0.7
    yaw.mu: 1.9
    yaw.lam: 0.7
    yaw.k11: 2.9
    yaw.k12: 0.04
    yaw.alpha1: 2.7
    yaw.beta1: 5.8
    yaw.k21: 0.4
    yaw.k22: 0.01
    yaw.alpha2: 0.1
    yaw.beta2: 0.2
    yaw.k31: 1.4
    yaw.k32: 0.03
    yaw.alpha3: 0.8
    yaw.beta3: 1.2
    yaw.gamma_p: 13.8
    yaw.gamma_d: 6.0
    yaw.lambda_s: 4.0
    yaw.adapt_sign: 1.0
    yaw.kp_min: 0.0
    yaw.kp_max: 50.0
    yaw.kd_min: 0.0
    yaw.kd_max: 50.0
    yaw.consequent_halfwidth: 0.05
    yaw.torque_limit: 0.2
    yaw.d_filter_hz: 10.0
    yaw.setpoint_rate_max: 3.0
    yaw.pid_kp: 0.8
    yaw.pid_ki: 0.3
    yaw.pid_kd: 0.15
    yaw.pid_d_filter_hz: 20.0
    yaw.pid_i_limit: 0.2
    yaw.sigma_p: 0.1
    yaw.sigma_d: 0.1
    yaw.adapt_deadzone: 0.0
    yaw.lambda_small: 6.0
    yaw.lambda_medium: 4.0
    yaw.lambda_large: 2.0
    yaw.lambda_tau_s: 0.2
    yaw.mf_v1_centers: [-1.0, -0.61, -0.31, 0.0, 0.31, 0.62, 1.0]
    yaw.mf_v1_sigma_upper: [0.18, 0.16, 0.15, 0.16, 0.16, 0.16, 0.17]
    yaw.mf_v1_sigma_lower: [0.09, 0.08, 0.075, 0.08, 0.08, 0.08, 0.085]
    yaw.mf_v2_centers: [-1.0, -0.64, -0.35, 0.0, 0.34, 0.63, 1.0]
    yaw.mf_v2_sigma_upper: [0.17, 0.16, 0.15, 0.16, 0.15, 0.17, 0.16]
    yaw.mf_v2_sigma_lower: [0.085, 0.08, 0.075, 0.08, 0.075, 0.085, 0.08]
    gains_search_path: tuned:controller
