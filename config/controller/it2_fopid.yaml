# The paper's printed Table 4 values for it2_fopid, with [I-2] (rows swapped) and
# [I-3] (sigma_lower = sigma_upper / 2). Tuned for the paper's plant, not ours:
# our stand model needs its own tuning (GWO). See presets.py for the rows chosen.
attitude_controller:
  ros__parameters:
    variant: it2_fopid
    roll.kp: 1.7
    roll.kd: 2.1
    roll.k1: 3.4
    roll.k2: 0.51
    roll.k3: 1.3
    roll.mu: 1.2
    roll.lam: 0.8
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
    yaw.mf_v1_centers: [-1.0, -0.61, -0.31, 0.0, 0.31, 0.62, 1.0]
    yaw.mf_v1_sigma_upper: [0.18, 0.16, 0.15, 0.16, 0.16, 0.16, 0.17]
    yaw.mf_v1_sigma_lower: [0.09, 0.08, 0.075, 0.08, 0.08, 0.08, 0.085]
    yaw.mf_v2_centers: [-1.0, -0.64, -0.35, 0.0, 0.34, 0.63, 1.0]
    yaw.mf_v2_sigma_upper: [0.17, 0.16, 0.15, 0.16, 0.15, 0.17, 0.16]
    yaw.mf_v2_sigma_lower: [0.085, 0.08, 0.075, 0.08, 0.075, 0.085, 0.08]
