# GWO search bounds (DESIGN 7; loaded by quad_tuning.design). Per-axis gains: [low, high] for
# all axes, or {roll: [..], pitch: [..], yaw: [..]}; a single number pins the field. Torque units
# are N m (the controller output is the body torque, limited by <axis>.torque_limit).
variant: adaptive_it2_nl_fopid
gains:
  gamma_p: [0.0, 50.0]       # adaptation rate of K_p, Eq. (21)
  gamma_d: [0.0, 10.0]       # adaptation rate of K_d, Eq. (22)
  sigma_p: [0.05, 2.0]       # 1/s     leakage of K_p towards its initial value [I-7]
  sigma_d: [0.05, 2.0]       # 1/s     leakage of K_d [I-7]
  lambda_small: [0.5, 20.0]  # 1/s     fuzzy sliding-surface slope for |e| ~ 0 [I-8]
  lambda_medium: [0.5, 20.0] # 1/s     ... for |e| ~ 7.5 deg
  lambda_large: [0.5, 20.0]  # 1/s     ... for |e| ~ 15 deg and beyond
  kp: [0.5, 20.0]            # 1/rad   input scaling of e (initial K_p(t) if adaptive)
  kd: [0.0, 5.0]             # s/rad   input scaling of edot
  k11: [0.0, 2.0]            # N m     Eq. (23): kappa_i = K_i1 + K_i2 / (1 + exp(alpha_i x^2))
  k12: [0.0, 2.0]
  alpha1: [0.0, 6.0]
  beta1: [0.2, 6.0]          # power of |x|; Table 4 lists values up to 5.9
  k21: [0.0, 2.0]
  k22: [0.0, 2.0]
  alpha2: [0.0, 6.0]
  beta2: [0.2, 6.0]
  k31: [0.0, 1.0]
  k32: [0.0, 1.0]
  alpha3: [0.0, 6.0]
  beta3: [0.2, 6.0]
  mu: [0.05, 1.95]
  lam: [0.05, 1.95]
mf:
  # Table 3 of the paper: centre bounds NL..PL ([I-2]: the c rows; NL and PL pinned at -1, +1),
  # upper widths within [0.1, 0.2]; sigma_lower = ratio * sigma_upper ([I-3]).
  shared_axes: true          # one MF set for all three axes, as Table 4 lists one per variant
  centers_low: [-1.0, -0.95, -0.5, -0.1, 0.1, 0.5, 1.0]
  centers_high: [-1.0, -0.5, -0.1, 0.1, 0.5, 0.95, 1.0]
  sigma_upper: [0.1, 0.2]
  sigma_lower_ratio: 0.5
fixed:
  lambda_mode: fuzzy        # [I-8] (fixed uses lambda_s, not tuned here)
