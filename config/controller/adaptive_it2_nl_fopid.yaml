# The paper's printed Table 4 values for adaptive_it2_nl_fopid, with [I-2] (rows swapped) and
# [I-3] (sigma_lower = sigma_upper / 2). Tuned for the paper's plant, not ours:
# our stand model needs its own tuning (GWO). See presets.py for the rows chosen.
attitude_controller:
  ros__parameters:
    variant: adaptive_it2_nl_fopid
    roll.kp: 1.5
    roll.kd: 1.8
    pitch.kp: 5.6
    pitch.kd: 2.6
    yaw.kp: 1.9
    yaw.kd: 2.5
    roll.gamma_p: 15.4
    roll.gamma_d: 0.2
    roll.lambda_s: 6.0
    roll.k11: 2.7
    roll.k12: 0.03
    roll.alpha1: 2.4
    roll.beta1: 5.1
    roll.k21: 0.3
    roll.k22: 0.01
    roll.alpha2: 0.1
    roll.beta2: 0.1
    roll.k31: 1.2
    roll.k32: 0.02
    roll.alpha3: 0.5
    roll.beta3: 0.9
    roll.mu: 1.3
    roll.lam: 0.6
    roll.mf_v1_centers: [-1.0, -0.58, -0.3, 0.0, 0.3, 0.58, 1.0]
    roll.mf_v1_sigma_upper: [0.15, 0.15, 0.15, 0.16, 0.15, 0.15, 0.15]
    roll.mf_v1_sigma_lower: [0.075, 0.075, 0.075, 0.08, 0.075, 0.075, 0.075]
    roll.mf_v2_centers: [-1.0, -0.59, -0.31, 0.0, 0.3, 0.58, 1.0]
    roll.mf_v2_sigma_upper: [0.16, 0.15, 0.15, 0.16, 0.15, 0.16, 0.15]
    roll.mf_v2_sigma_lower: [0.08, 0.075, 0.075, 0.08, 0.075, 0.08, 0.075]
    pitch.gamma_p: 23.1
    pitch.gamma_d: 0.6
    pitch.lambda_s: 5.0
    pitch.k11: 7.1
    pitch.k12: 0.24
    pitch.alpha1: 3.1
    pitch.beta1: 4.9
    pitch.k21: 0.9
    pitch.k22: 0.01
    pitch.alpha2: 0.2
    pitch.beta2: 0.2
    pitch.k31: 1.5
    pitch.k32: 0.04
    pitch.alpha3: 0.8
    pitch.beta3: 0.8
    pitch.mu: 1.1
    pitch.lam: 0.8
    pitch.mf_v1_centers: [-1.0, -0.58, -0.3, 0.0, 0.3, 0.58, 1.0]
    pitch.mf_v1_sigma_upper: [0.15, 0.15, 0.15, 0.16, 0.15, 0.15, 0.15]
    pitch.mf_v1_sigma_lower: [0.075, 0.075, 0.075, 0.08, 0.075, 0.075, 0.075]
    pitch.mf_v2_centers: [-1.0, -0.59, -0.31, 0.0, 0.3, 0.58, 1.0]
    pitch.mf_v2_sigma_upper: [0.16, 0.15, 0.15, 0.16, 0.15, 0.16, 0.15]
    pitch.mf_v2_sigma_lower: [0.08, 0.075, 0.075, 0.08, 0.075, 0.08, 0.075]
    yaw.gamma_p: 9.8
    yaw.gamma_d: 5.3
    yaw.lambda_s: 3.0
    yaw.k11: 11.1
    yaw.k12: 1.2
    yaw.alpha1: 4.5
    yaw.beta1: 5.2
    yaw.k21: 0.04
    yaw.k22: 0.01
    yaw.alpha2: 0.1
    yaw.beta2: 0.1
    yaw.k31: 0.6
    yaw.k32: 0.02
    yaw.alpha3: 0.2
    yaw.beta3: 0.9
    yaw.mu: 1.8
    yaw.lam: 0.6
    yaw.mf_v1_centers: [-1.0, -0.58, -0.3, 0.0, 0.3, 0.58, 1.0]
    yaw.mf_v1_sigma_upper: [0.15, 0.15, 0.15, 0.16, 0.15, 0.15, 0.15]
    yaw.mf_v1_sigma_lower: [0.075, 0.075, 0.075, 0.08, 0.075, 0.075, 0.075]
    yaw.mf_v2_centers: [-1.0, -0.59, -0.31, 0.0, 0.3, 0.58, 1.0]
    yaw.mf_v2_sigma_upper: [0.16, 0.15, 0.15, 0.16, 0.15, 0.16, 0.15]
    yaw.mf_v2_sigma_lower: [0.08, 0.075, 0.075, 0.08, 0.075, 0.08, 0.075]
