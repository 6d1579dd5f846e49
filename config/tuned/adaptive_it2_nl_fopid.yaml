# Tuned by GWO (30 runs x 30 agents x 30 iterations, seed 1, protocol robust) on pulse: best J = 24.1884 deg s (refinement of start 0).
# Produced by: python -m quad_tuning.tune --variant all --out config/tuned
attitude_controller:
  ros__parameters:
    variant: adaptive_it2_nl_fopid
    lambda_mode: fuzzy
    roll.gamma_p: 0.0
    pitch.gamma_p: 0.0
    yaw.gamma_p: 50.0
    roll.gamma_d: 0.0
    pitch.gamma_d: 0.0
    yaw.gamma_d: 8.5
    roll.sigma_p: 0.1
    pitch.sigma_p: 0.1
    yaw.sigma_p: 0.05
    roll.sigma_d: 0.1
    pitch.sigma_d: 0.1
    yaw.sigma_d: 0.3425
    roll.lambda_small: 12.0
    pitch.lambda_small: 9.0
    yaw.lambda_small: 20.0
    roll.lambda_medium: 8.0
    pitch.lambda_medium: 6.0
    yaw.lambda_medium: 20.0
    roll.lambda_large: 4.0
    pitch.lambda_large: 3.0
    yaw.lambda_large: 20.0
    roll.kp: 5.71686641206773
    pitch.kp: 6.109883657638838
    yaw.kp: 20.0
    roll.kd: 0.44862677626548936
    pitch.kd: 0.45860753602321114
    yaw.kd: 1.4543980626795634
    roll.k11: 0.1997624857560607
    pitch.k11: 0.26577433909143106
    yaw.k11: 0.07281212084012706
    roll.k12: 0.0
    pitch.k12: 0.0
    yaw.k12: 0.0
    roll.alpha1: 0.0
    pitch.alpha1: 0.0
    yaw.alpha1: 0.0
    roll.beta1: 1.0
    pitch.beta1: 1.0
    yaw.beta1: 1.0
    roll.k21: 0.47960593009865726
    pitch.k21: 0.11731681113041798
    yaw.k21: 0.0
    roll.k22: 0.0
    pitch.k22: 0.025
    yaw.k22: 0.0
    roll.alpha2: 0.0
    pitch.alpha2: 0.9000000000000001
    yaw.alpha2: 0.0
    roll.beta2: 1.0
    pitch.beta2: 1.0725
    yaw.beta2: 1.0
    roll.k31: 0.003959758584291717
    pitch.k31: 0.02296821247180554
    yaw.k31: 0.019077720582586236
    roll.k32: 0.0
    pitch.k32: 0.0
    yaw.k32: 0.0
    roll.alpha3: 0.0
    pitch.alpha3: 0.0
    yaw.alpha3: 0.0
    roll.beta3: 1.0
    pitch.beta3: 1.0
    yaw.beta3: 1.435
    roll.mu: 1.2620949764880667
    pitch.mu: 0.8020739552594661
    yaw.mu: 0.6811403665548285
    roll.lam: 0.16193236894467375
    pitch.lam: 0.39898479196275094
    yaw.lam: 0.8422760888668969
    roll.mf_v1_centers: [-1.0, -0.5507886293631016, -0.17815228123581062, -0.01919825024828601, 0.43500109006465376,
      0.5748826972065882, 1.0]
    roll.mf_v1_sigma_upper: [0.1, 0.1, 0.19471177561289263, 0.1805287506788581, 0.2, 0.1390487710897781,
      0.1]
    roll.mf_v1_sigma_lower: [0.05, 0.05, 0.09735588780644631, 0.09026437533942905, 0.1, 0.06952438554488904,
      0.05]
    roll.mf_v2_centers: [-1.0, -0.7892248850555029, -0.42923844255369276, 0.029915546028561876, 0.17136418504861273,
      0.6397863334726145, 1.0]
    roll.mf_v2_sigma_upper: [0.1, 0.1, 0.1336120080938425, 0.2, 0.16314378656039433, 0.1, 0.1]
    roll.mf_v2_sigma_lower: [0.05, 0.05, 0.06680600404692125, 0.1, 0.08157189328019716, 0.05, 0.05]
    pitch.mf_v1_centers: [-1.0, -0.5507886293631016, -0.17815228123581062, -0.01919825024828601, 0.43500109006465376,
      0.5748826972065882, 1.0]
    pitch.mf_v1_sigma_upper: [0.1, 0.1, 0.19471177561289263, 0.1805287506788581, 0.2, 0.1390487710897781,
      0.1]
    pitch.mf_v1_sigma_lower: [0.05, 0.05, 0.09735588780644631, 0.09026437533942905, 0.1, 0.06952438554488904,
      0.05]
    pitch.mf_v2_centers: [-1.0, -0.7892248850555029, -0.42923844255369276, 0.029915546028561876, 0.17136418504861273,
      0.6397863334726145, 1.0]
    pitch.mf_v2_sigma_upper: [0.1, 0.1, 0.1336120080938425, 0.2, 0.16314378656039433, 0.1, 0.1]
    pitch.mf_v2_sigma_lower: [0.05, 0.05, 0.06680600404692125, 0.1, 0.08157189328019716, 0.05, 0.05]
    yaw.mf_v1_centers: [-1.0, -0.5507886293631016, -0.17815228123581062, -0.01919825024828601, 0.43500109006465376,
      0.5748826972065882, 1.0]
    yaw.mf_v1_sigma_upper: [0.1, 0.1, 0.19471177561289263, 0.1805287506788581, 0.2, 0.1390487710897781,
      0.1]
    yaw.mf_v1_sigma_lower: [0.05, 0.05, 0.09735588780644631, 0.09026437533942905, 0.1, 0.06952438554488904,
      0.05]
    yaw.mf_v2_centers: [-1.0, -0.7892248850555029, -0.42923844255369276, 0.029915546028561876, 0.17136418504861273,
      0.6397863334726145, 1.0]
    yaw.mf_v2_sigma_upper: [0.1, 0.1, 0.1336120080938425, 0.2, 0.16314378656039433, 0.1, 0.1]
    yaw.mf_v2_sigma_lower: [0.05, 0.05, 0.06680600404692125, 0.1, 0.08157189328019716, 0.05, 0.05]
