"""Resistive force laws per unit length of a plate element.

An element with unit tangent t̂ and normal n̂ moving with velocity v has u = v·t̂, w = v·n̂.

Granular (horizontal-plane gRFT; the smooth closed form of Maladen et al., Science 326, 2009,
F_par = C_F cos ψ, F_perp = C_S sin β0 + C_F sin ψ, tan β0 = cot γ0 sin ψ, ψ the angle between the
velocity and the plate), per unit length, with |v|_ε = √(u² + w² + ε²)::

    f_par  = −C_F u / |v|_ε
    f_perp = −[C_S cot γ0 · w / √(u² + w²/sin²γ0 + ε²) + C_F w / |v|_ε]
    f      = (f_par t̂ + f_perp n̂) · z_mid · h

At ψ = 90° (u = 0, |w| ≫ ε), |f_perp| / (z_mid h) = C_S cos γ0 + C_F; the law is rate-independent
up to the smoothing ε [cm/s]. C_S, C_F are stresses per unit depth [N/cm³].

Viscous (low-Reynolds-number resistive-force theory, Gray & Hancock, J. Exp. Biol. 32, 1955)::

    f = −(C_par u t̂ + C_perp w n̂),    C_perp / C_par = 2 for a slender body,

with C_par, C_perp [N·s/cm²]. Both laws are multiplied by the depth scale s (MODEL.md).
"""
from __future__ import annotations

import casadi as ca


def granular_force(v, t, n, *, C_S, C_F, gamma0, z_mid, height, eps):
    """gRFT force per unit length [N/cm] on an element with velocity v [cm/s]."""
    u = ca.dot(v, t)
    w = ca.dot(v, n)
    speed = ca.sqrt(u ** 2 + w ** 2 + eps ** 2)
    cot_g = ca.cos(gamma0) / ca.sin(gamma0)
    f_par = -C_F * u / speed
    f_perp = -(C_S * cot_g * w / ca.sqrt(u ** 2 + w ** 2 / ca.sin(gamma0) ** 2 + eps ** 2)
               + C_F * w / speed)
    return (f_par * t + f_perp * n) * z_mid * height


def viscous_force(v, t, n, *, C_par, C_perp):
    """Linear resistive force per unit length [N/cm] on an element with velocity v [cm/s]."""
    return -(C_par * ca.dot(v, t) * t + C_perp * ca.dot(v, n) * n)
