# GWO search bounds (DESIGN 7; loaded by quad_tuning.design). Per-axis gains: [low, high] for
# all axes, or {roll: [..], pitch: [..], yaw: [..]}; a single number pins the field. Torque units
# are N m (the controller output is the body torque, limited by <axis>.torque_limit).
variant: it2_nl_fopid
gains:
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
