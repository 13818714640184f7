"""Resistive force laws per unit length of a plate element, one registry entry each.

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

with C_par, C_perp [N·s/cm²]. Both laws are multiplied by the depth scale s (docs/MODEL.md).

Adding a law: a frozen dataclass of its coefficients (validated in ``__post_init__``), a force
function ``force(v, t, n, coefficients, mechanism)``, and one :func:`register` call below. The
problem file's ``medium.law`` names it and ``medium.<name>`` holds its coefficients; nothing else
changes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca

from ..validate import number


@dataclass(frozen=True)
class Law:
    """A registered medium law: its name, coefficient dataclass and force function."""
    name: str
    coefficients: type
    force: Callable        # (v, t, n, coefficients, mechanism) -> f (2,) [N/cm]
    doc: str


LAWS: dict[str, Law] = {}


def register(law: Law) -> Law:
    LAWS[law.name] = law
    return law


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Granular:
    """gRFT coefficients per unit depth: C_S, C_F [N/cm³], γ0 [rad]; z_mid [cm]; ε [cm/s]."""
    C_S: float
    C_F: float
    gamma0: float
    z_mid_cm: float
    eps_cm_s: float = 1.0

    def __post_init__(self):
        number("medium.granular.C_S", self.C_S, lo=0, unit="N/cm³")
        number("medium.granular.C_F", self.C_F, lo=0, unit="N/cm³")
        number("medium.granular.gamma0", self.gamma0, lo=0, hi=math.pi / 2, lo_open=True,
               hi_open=True, unit="rad")
        number("medium.granular.z_mid_cm", self.z_mid_cm, lo=0, lo_open=True, unit="cm")
        number("medium.granular.eps_cm_s", self.eps_cm_s, lo=0, lo_open=True, unit="cm/s")


def granular_force(v, t, n, c: Granular, mechanism):
    """gRFT force per unit length [N/cm] on an element with velocity v [cm/s]."""
    u = ca.dot(v, t)
    w = ca.dot(v, n)
    eps = c.eps_cm_s
    speed = ca.sqrt(u ** 2 + w ** 2 + eps ** 2)
    cot_g = math.cos(c.gamma0) / math.sin(c.gamma0)
    f_par = -c.C_F * u / speed
    f_perp = -(c.C_S * cot_g * w / ca.sqrt(u ** 2 + w ** 2 / math.sin(c.gamma0) ** 2 + eps ** 2)
               + c.C_F * w / speed)
    return (f_par * t + f_perp * n) * c.z_mid_cm * mechanism.plate_height_cm


register(Law("granular", Granular, granular_force,
             "horizontal-plane granular resistive force theory (smoothed closed form)"))


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Viscous:
    """Linear (low-Reynolds-number) resistive-force coefficients per unit length [N·s/cm²]."""
    C_par: float
    C_perp: float

    def __post_init__(self):
        number("medium.viscous.C_par", self.C_par, lo=0, unit="N·s/cm²")
        number("medium.viscous.C_perp", self.C_perp, lo=0, unit="N·s/cm²")


def viscous_force(v, t, n, c: Viscous, mechanism):
    """Linear resistive force per unit length [N/cm] on an element with velocity v [cm/s]."""
    return -(c.C_par * ca.dot(v, t) * t + c.C_perp * ca.dot(v, n) * n)


register(Law("viscous", Viscous, viscous_force, "linear viscous resistive-force theory"))
