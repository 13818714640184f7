"""Joint torques of the passive joints (generalised forces on q, [N·cm]), one registry entry per
spring type.

Smoothed ramp sp(a) = ½(a + √(a² + δ²) − δ): sp(0) = 0, sp(a) → max(a, 0) as δ → 0.

- ``asymmetric`` linear spring: τ(q) = −(k− q + (k+ − k−) sp(q)); k+ acts for q > 0 (power-stroke
  bending), k− for q < 0 (recovery folding).
- ``symmetric``: the same with k− = k+ (one stiffness per joint; k_minus follows k_plus).
- ``hard_stop`` (the prior design): free for θ_low ≤ q ≤ 0, stiff K_stop outside:
  τ(q) = −K_stop sp(q) + K_stop sp(θ_low − q).
- damper on every joint: −c q̇.
- fold contact on every joint, whatever its spring: a link cannot pass through its neighbour.
  Beyond |q| = q_lim (``mechanism.fold_limit_deg``, 180° where a link lies on its neighbour) a
  stiff contact K_f (``mechanism.fold_stiffness``) pushes back:

      τ_fold(q) = −K_f r(q − q_lim) + K_f r(−q_lim − q),
      r(a) = 0 (a ≤ 0),  a²/(2δ_f) (0 < a < δ_f),  a − δ_f/2 (a ≥ δ_f).

  r is C¹ and *exactly zero inside the limit*: unlike the soft-plus sp, whose tail acts before
  the stop (sp(−a) ≈ −δ/2 + δ²/(4a), a torque of K δ²/(4a), 4.3 N·cm at 1.6° from the stop for
  K = 5000, δ = 0.01), the contact cannot change a motion that stays inside the limit — the
  reference's figures are unchanged to the last digit.
Source: docs/MODEL.md (the paper's Fig. 3a–c).

Adding a spring type: a torque function ``torque(q, P, design)`` over the parameter blocks ``P``
(see :class:`codesign.model.ParamLayout`) and one :func:`register` call naming the design fields
the co-design may free for it. Nothing else changes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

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


def onset_ramp(a, delta):
    """r(a): 0 for a ≤ 0, a²/(2δ) for 0 < a < δ, a − δ/2 beyond (C¹, exactly zero for a ≤ 0)."""
    return ca.if_else(a <= 0, 0, ca.if_else(a < delta, a ** 2 / (2 * delta), a - delta / 2))


def fold_torque(q, limit_rad, stiffness, delta):
    """Contact torque [N·cm] that stops a joint at ±limit_rad (zero inside)."""
    return -stiffness * onset_ramp(q - limit_rad, delta) + stiffness * onset_ramp(
        -limit_rad - q, delta)


@dataclass(frozen=True)
class SpringType:
    """A registered spring type.

    torque(q, P, design) -> τ (m,) [N·cm] with P the parameter blocks (k_plus, k_minus, damping,
    theta_low) as CasADi symbols; free_fields: the design fields the co-design may free;
    tied: fields that follow another ({"design.k_minus": "design.k_plus"} for symmetric)."""
    name: str
    torque: Callable
    free_fields: tuple
    tied: dict = field(default_factory=dict)
    doc: str = ""


SPRINGS: dict[str, SpringType] = {}


def register(spring: SpringType) -> SpringType:
    SPRINGS[spring.name] = spring
    return spring


register(SpringType(
    "asymmetric",
    lambda q, P, d: asymmetric_torque(q, P["k_plus"], P["k_minus"], d.smoothing_rad),
    ("design.k_plus", "design.k_minus", "design.damping"),
    doc="k+ for power-stroke bending, k− for recovery folding"))
register(SpringType(
    "symmetric",
    lambda q, P, d: asymmetric_torque(q, P["k_plus"], P["k_plus"], d.smoothing_rad),
    ("design.k_plus", "design.damping"), tied={"design.k_minus": "design.k_plus"},
    doc="one stiffness per joint (k− = k+)"))
register(SpringType(
    "hard_stop",
    lambda q, P, d: hard_stop_torque(q, P["theta_low"], d.k_stop, d.smoothing_rad),
    ("design.theta_low_deg", "design.damping"),
    doc="free for θ_low ≤ q ≤ 0, a stiff stop K_stop outside"))
