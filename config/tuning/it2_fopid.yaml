# GWO search bounds (DESIGN 7; loaded by quad_tuning.design). Per-axis gains: [low, high] for
# all axes, or {roll: [..], pitch: [..], yaw: [..]}; a single number pins the field. Torque units
# are N m (the controller output is the body torque, limited by <axis>.torque_limit).
variant: it2_fopid
gains:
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
