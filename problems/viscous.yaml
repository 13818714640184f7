# The reference mechanism and stroke in a low-Reynolds-number viscous fluid. Units: cm, s, N, rad.
# Linear resistive-force theory (Gray & Hancock, J. Exp. Biol. 32:802, 1955): per unit length
#   f = -(C_par u t + C_perp w n),  C_perp / C_par = 2 (slender-body limit).
# C_par ~ 2 pi mu / (ln(2 lambda / b) - 1/2); with lambda = 2 cm (a link), b = 0.1 cm the log term is
# ~3.2, so C_par = 0.05 N·s/cm^2 is a fluid of mu ~ 0.025 N·s/cm^2 = 250 Pa·s (a very viscous
# silicone oil or a fluidised wet-sand slurry). Assumed, chosen so that viscous and granular forces
# are of the same order at the stroke's speeds (tip ~50 cm/s); not measured.
name: viscous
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
  law: viscous
  depth_scale: 1           # for the viscous law a plain force scale
  viscous:
    C_par: 0.05            # N·s/cm^2, tangential
    C_perp: 0.10           # N·s/cm^2, normal (C_perp / C_par = 2)
simulation:
  cycles: 10
  steps_per_cycle: 400
  newton_tol: 1.0e-9
  max_newton_iter: 50
  max_subdivisions: 8
