# GWO search bounds (DESIGN 7; loaded by quad_tuning.design). Per-axis gains: [low, high] for
# all axes, or {roll: [..], pitch: [..], yaw: [..]}; a single number pins the field. Torque units
# are N m (the controller output is the body torque, limited by <axis>.torque_limit).
variant: adaptive_it2_fopid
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
  k1: [0.0, 2.0]             # N m     FOPID proportional gain K1 [I-5]
  k2: [0.0, 2.0]             # N m/s^lam  integral gain K2
  k3: [0.0, 1.0]             # N m s^mu   derivative gain K3
  mu: [0.05, 1.95]           # derivative order, (0, 2)
  lam: [0.05, 1.95]          # integral order, (0, 2)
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
