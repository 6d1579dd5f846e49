# The paper's printed Table 4 values for it2_nl_fopid, with [I-2] (rows swapped) and
# [I-3] (sigma_lower = sigma_upper / 2). Tuned for the paper's plant, not ours:
# our stand model needs its own tuning (GWO). See presets.py for the rows chosen.
attitude_controller:
  ros__parameters:
    variant: it2_nl_fopid
    roll.kp: 1.5
    roll.kd: 1.8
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
    roll.mu: 1.1
    roll.lam: 0.9
    roll.mf_v1_centers: [-1.0, -0.6, -0.31, 0.0, 0.31, 0.59, 1.0]
    roll.mf_v1_sigma_upper: [0.17, 0.15, 0.15, 0.16, 0.16, 0.15, 0.17]
    roll.mf_v1_sigma_lower: [0.085, 0.075, 0.075, 0.08, 0.08, 0.075, 0.085]
    roll.mf_v2_centers: [-1.0, -0.62, -0.33, 0.0, 0.32, 0.61, 1.0]
    roll.mf_v2_sigma_upper: [0.17, 0.16, 0.16, 0.17, 0.15, 0.17, 0.17]
    roll.mf_v2_sigma_lower: [0.085, 0.08, 0.08, 0.085, 0.075, 0.085, 0.085]
    pitch.kp: 5.6
    pitch.kd: 2.6
    pitch.k11: 7.6
    pitch.k12: 0.21
    pitch.alpha1: 3.4
    pitch.beta1: 5.6
    pitch.k21: 1.1
    pitch.k22: 0.02
    pitch.alpha2: 0.3
    pitch.beta2: 0.4
    pitch.k31: 1.7
    pitch.k32: 0.06
    pitch.alpha3: 1.1
    pitch.beta3: 1.3
    pitch.mu: 1.3
    pitch.lam: 0.9
    pitch.mf_v1_centers: [-1.0, -0.6, -0.31, 0.0, 0.31, 0.59, 1.0]
    pitch.mf_v1_sigma_upper: [0.17, 0.15, 0.15, 0.16, 0.16, 0.15, 0.17]
    pitch.mf_v1_sigma_lower: [0.085, 0.075, 0.075, 0.08, 0.08, 0.075, 0.085]
    pitch.mf_v2_centers: [-1.0, -0.62, -0.33, 0.0, 0.32, 0.61, 1.0]
    pitch.mf_v2_sigma_upper: [0.17, 0.16, 0.16, 0.17, 0.15, 0.17, 0.17]
    pitch.mf_v2_sigma_lower: [0.085, 0.08, 0.08, 0.085, 0.075, 0.085, 0.085]
    yaw.kp: 1.9
    yaw.kd: 2.5
    yaw.k11: 10.9
    yaw.k12: 1.5
    yaw.alpha1: 4.9
    yaw.beta1: 5.9
    yaw.k21: 0.06
    yaw.k22: 0.01
    yaw.alpha2: 0.1
    yaw.beta2: 0.1
    yaw.k31: 0.6
    yaw.k32: 0.02
    yaw.alpha3: 0.2
    yaw.beta3: 0.9
    yaw.mu: 1.8
    yaw.lam: 0.6
    yaw.mf_v1_centers: [-1.0, -0.6, -0.31, 0.0, 0.31, 0.59, 1.0]
    yaw.mf_v1_sigma_upper: [0.17, 0.15, 0.15, 0.16, 0.16, 0.15, 0.17]
    yaw.mf_v1_sigma_lower: [0.085, 0.075, 0.075, 0.08, 0.08, 0.075, 0.085]
    yaw.mf_v2_centers: [-1.0, -0.62, -0.33, 0.0, 0.32, 0.61, 1.0]
    yaw.mf_v2_sigma_upper: [0.17, 0.16, 0.16, 0.17, 0.15, 0.17, 0.17]
    yaw.mf_v2_sigma_lower: [0.085, 0.08, 0.08, 0.085, 0.075, 0.085, 0.085]
