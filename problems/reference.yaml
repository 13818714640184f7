# The reference model of docs/MODEL.md, exactly. Units: cm, s, N, rad.
name: reference
mechanism:
  links: 5                 # joint 1 actuated, joints 2..5 passive
  link_length_cm: 2.0      # L
  plate_height_cm: 2.0     # h
stroke:
  period_s: 1.1538461538461537   # T = 60/52 s (52 rpm): one power + one recovery stroke
  amplitude_deg: 180             # link 1 sweeps 0 -> pi -> 0 at constant angular speed
design:
  spring: asymmetric
  k_plus: 700              # N·cm/rad, resists power-stroke bending (q > 0)
  k_minus: 100             # N·cm/rad, resists recovery-stroke folding (q < 0)
  theta_low_deg: -45       # used only by spring: hard_stop
  damping: 0.1             # N·cm·s/rad on every passive joint
  smoothing_rad: 0.01      # delta of sp(a)
  k_stop: 5000             # N·cm/rad, hard-stop stiffness (spring: hard_stop)
body:
  drag_N: 0                # Coulomb body drag F_b
  drag_smoothing_cm_s: 1.0 # eps_b
medium:
  law: granular
  depth_scale: 1           # s = z_target / z_reference
  granular:                # assumed, not measured (order of published gRFT stresses, glass beads)
    C_S: 0.12              # N/cm^3
    C_F: 0.05              # N/cm^3
    gamma0: 0.2            # rad
    z_mid_cm: 14           # depth of the plate's mid-height (bottom at 15 cm, h = 2 cm)
    eps_cm_s: 1.0          # velocity smoothing
simulation:
  cycles: 10
  steps_per_cycle: 400
  newton_tol: 1.0e-9
  max_newton_iter: 50
  max_subdivisions: 8
codesign:                  # what `codesign solve` chooses (the model above is unaffected)
  free: [design.k_minus]   # a scalar field: one uniform k- for every joint (k+ stays 700)
  objective: max_displacement
  steps_per_cycle: 400
