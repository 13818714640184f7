name: reference
mechanism:
  links: 5
  link_length_cm: 2.0
  plate_height_cm: 2.0
  fold_limit_deg: 180.0
  fold_stiffness: 5000.0
  fold_smoothing_rad: 0.01
  actuation: proximal
  joint_knots: 12
stroke:
  period_s: 1.1538461538461537
  amplitude_deg: 180
  shape: triangle
  power_fraction: 0.5
  knots_deg: null
  range_deg:
  - 0.0
  - 180.0
  max_rate_deg_s: null
  max_torque_Ncm: null
design:
  spring: asymmetric
  k_plus: 700.0
  k_minus: 100.0
  theta_low_deg: -45.0
  damping: 0.1
  smoothing_rad: 0.01
  k_stop: 5000
body:
  drag_N: 0
  drag_smoothing_cm_s: 1.0
medium:
  law: granular
  depth_scale: 1
  granular:
    C_S: 0.12
    C_F: 0.05
    gamma0: 0.2
    z_mid_cm: 14
    eps_cm_s: 1.0
simulation:
  cycles: 10
  steps_per_cycle: 400
  newton_tol: 1.0e-09
  max_newton_iter: 50
  max_subdivisions: 8
codesign:
  free:
  - design.k_minus
  bounds:
    design.k_plus:
    - 0.0
    - 700.0
    design.k_minus:
    - 0.0
    - 700.0
    design.damping:
    - 0.0
    - 1.0
    design.theta_low_deg:
    - -90.0
    - 0.0
    stroke.knots_deg:
    - -360.0
    - 360.0
    stroke.power_fraction:
    - 0.05
    - 0.95
  objective: max_displacement
  torque_budget_N2cm2: null
  min_displacement_cm: null
  steps_per_cycle: 400
  multistart: 0
  seed: 0
  screen_steps_per_cycle: 200
  screen_keep: 3
  verify_rel_tol: 0.01
  verify_floor_cm: 0.01
  halving_rel_tol: 0.02
  ipopt: {}
