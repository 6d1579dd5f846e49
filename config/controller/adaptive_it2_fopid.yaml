# The paper's printed Table 4 values for adaptive_it2_fopid, with [I-2] (rows swapped) and
# [I-3] (sigma_lower = sigma_upper / 2). Tuned for the paper's plant, not ours:
# our stand model needs its own tuning (GWO). See presets.py for the rows chosen.
attitude_controller:
  ros__parameters:
    variant: adaptive_it2_fopid
    roll.kp: 1.7
    roll.kd: 2.1
    pitch.kp: 5.8
    pitch.kd: 2.9
    yaw.kp: 1.8
    yaw.kd: 2.4
    roll.gamma_p: 17.2
    roll.gamma_d: 0.1
    roll.lambda_s: 8.0
    roll.k1: 4.3
    roll.k2: 0.48
    roll.k3: 1.1
    roll.mu: 1.0
    roll.lam: 0.9
    roll.mf_v1_centers: [-1.0, -0.58, -0.31, 0.0, 0.3, 0.59, 1.0]
    roll.mf_v1_sigma_upper: [0.17, 0.16, 0.15, 0.16, 0.16, 0.15, 0.17]
    roll.mf_v1_sigma_lower: [0.085, 0.08, 0.075, 0.08, 0.08, 0.075, 0.085]
    roll.mf_v2_centers: [-1.0, -0.6, -0.32, 0.0, 0.3, 0.6, 1.0]
    roll.mf_v2_sigma_upper: [0.18, 0.16, 0.15, 0.16, 0.15, 0.16, 0.18]
    roll.mf_v2_sigma_lower: [0.09, 0.08, 0.075, 0.08, 0.075, 0.08, 0.09]
    pitch.gamma_p: 25.1
    pitch.gamma_d: 0.7
    pitch.lambda_s: 6.0
    pitch.k1: 6.8
    pitch.k2: 1.01
    pitch.k3: 1.6
    pitch.mu: 1.3
    pitch.lam: 0.7
    pitch.mf_v1_centers: [-1.0, -0.58, -0.31, 0.0, 0.3, 0.59, 1.0]
    pitch.mf_v1_sigma_upper: [0.17, 0.16, 0.15, 0.16, 0.16, 0.15, 0.17]
    pitch.mf_v1_sigma_lower: [0.085, 0.08, 0.075, 0.08, 0.08, 0.075, 0.085]
    pitch.mf_v2_centers: [-1.0, -0.6, -0.32, 0.0, 0.3, 0.6, 1.0]
    pitch.mf_v2_sigma_upper: [0.18, 0.16, 0.15, 0.16, 0.15, 0.16, 0.18]
    pitch.mf_v2_sigma_lower: [0.09, 0.08, 0.075, 0.08, 0.075, 0.08, 0.09]
    yaw.gamma_p: 13.8
    yaw.gamma_d: 6.0
    yaw.lambda_s: 4.0
    yaw.k1: 11.4
    yaw.k2: 0.09
    yaw.k3: 0.8
    yaw.mu: 1.6
    yaw.lam: 0.5
    yaw.mf_v1_centers: [-1.0, -0.58, -0.31, 0.0, 0.3, 0.59, 1.0]
    yaw.mf_v1_sigma_upper: [0.17, 0.16, 0.15, 0.16, 0.16, 0.15, 0.17]
    yaw.mf_v1_sigma_lower: [0.085, 0.08, 0.075, 0.08, 0.08, 0.075, 0.085]
    yaw.mf_v2_centers: [-1.0, -0.6, -0.32, 0.0, 0.3, 0.6, 1.0]
    yaw.mf_v2_sigma_upper: [0.18, 0.16, 0.15, 0.16, 0.15, 0.16, 0.18]
    yaw.mf_v2_sigma_lower: [0.09, 0.08, 0.075, 0.08, 0.075, 0.08, 0.09]
