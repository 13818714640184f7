"""Joint torques of the passive joints (generalised forces on q, [N·cm]).

Smoothed ramp sp(a) = ½(a + √(a² + δ²) − δ): sp(0) = 0, sp(a) → max(a, 0) as δ → 0.

- asymmetric linear spring: τ(q) = −(k− q + (k+ − k−) sp(q)); k+ acts for q > 0 (power-stroke
  bending), k− for q < 0 (recovery folding). Symmetric: k+ = k−.
- hard stop (the prior design): free for θ_low ≤ q ≤ 0, stiff K_stop outside:
  τ(q) = −K_stop sp(q) + K_stop sp(θ_low − q).
- damper: −c q̇.
Source: MODEL.md (the paper's Fig. 3a–c).
"""
from __future__ import annotations

import casadi as ca


def soft_plus(a, delta):
    """sp(a) = ½(a + √(a² + δ²) − δ) [same unit as a]."""
    return 0.5 * (a + ca.sqrt(a ** 2 + delta ** 2) - delta)


def asymmetric_torque(q, k_plus, k_minus, delta):
    return -(k_minus * q + (k_plus - k_minus) * soft_plus(q, delta))


def hard_stop_torque(q, theta_low, k_stop, delta):
    return -k_stop * soft_plus(q, delta) + k_stop * soft_plus(theta_low - q, delta)


def damper_torque(qdot, c):
    return -c * qdot
