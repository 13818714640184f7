"""Assembly of the quasi-static model into CasADi functions.

The links are massless, so at every instant the generalised forces balance on every unactuated
coordinate (principle of virtual work, Q_k = Σ_e w_e f_e · ∂r_e/∂g_k over the Gauss points e):

    R_x   = s Q^medium_x + F_body(ẋ)                                   = 0   [N]
    R_q_i = s Q^medium_q_i + τ_spring(q_i) + τ_fold(q_i) − c_i q̇_i        = 0   [N·cm]
    T     = −s Q^medium_φ1                                                  [N·cm]

T is the actuator torque at joint 1 (the stroke is prescribed, so the motor supplies whatever
balances the medium's torque on the chain). F_body = −F_b ẋ / √(ẋ² + ε_b²), s the depth scale.

Implicit Euler (the paper's integrator): with y = (x, q) and the stroke on the grid φ1_n, one step
of length h solves for the velocity v = (y_{n+1} − y_n)/h

    G(v) = R(y_n + h v, v, φ1_{n+1}, (φ1_{n+1} − φ1_n)/h) = 0,

whose Jacobian dG/dv = ∂R/∂ẏ + h ∂R/∂y CasADi forms exactly. The forward simulator and the cycle
NLP both call these same functions.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from . import kinematics, media, springs

if TYPE_CHECKING:                        # problem.py imports the registries of this package
    from ..problem import Problem


@dataclass(frozen=True)
class ParamLayout:
    """Named layout of the design-parameter vector p (so no index arithmetic leaks out).

    Blocks, each of length m (passive joints) unless noted: k_plus [N·cm/rad], k_minus [N·cm/rad],
    damping [N·cm·s/rad], theta_low [rad]; then drag_N [N] (1) and depth_scale [-] (1).
    """
    m: int

    BLOCKS = ("k_plus", "k_minus", "damping", "theta_low")

    @property
    def size(self) -> int:
        return 4 * self.m + 2

    def slice(self, name: str) -> slice:
        if name in self.BLOCKS:
            i = self.BLOCKS.index(name)
            return slice(i * self.m, (i + 1) * self.m)
        if name == "drag_N":
            return slice(4 * self.m, 4 * self.m + 1)
        if name == "depth_scale":
            return slice(4 * self.m + 1, 4 * self.m + 2)
        raise KeyError(f"unknown parameter block {name!r}; known: "
                       f"{', '.join(self.BLOCKS + ('drag_N', 'depth_scale'))}")

    def pack(self, **blocks) -> np.ndarray:
        p = np.full(self.size, np.nan)
        for name, value in blocks.items():
            p[self.slice(name)] = value
        if np.isnan(p).any():
            missing = [b for b in self.BLOCKS + ("drag_N", "depth_scale")
                       if np.isnan(p[self.slice(b)]).any()]
            raise ValueError(f"ParamLayout.pack: missing blocks {missing}")
        return p

    def unpack(self, p) -> dict:
        return {b: p[self.slice(b)] for b in self.BLOCKS + ("drag_N", "depth_scale")}


def params_from_problem(problem: Problem) -> np.ndarray:
    """The numeric parameter vector p of a problem's design, body and medium."""
    layout = ParamLayout(problem.mechanism.passive_joints)
    return layout.pack(
        k_plus=problem.joint_values("k_plus"),
        k_minus=problem.joint_values("k_minus"),
        damping=problem.joint_values("damping"),
        theta_low=np.deg2rad(problem.joint_values("theta_low_deg")),
        drag_N=problem.body.drag_N,
        depth_scale=problem.medium.depth_scale,
    )


@dataclass(frozen=True)
class Model:
    """The symbolic model of one problem's mechanism, medium and spring family.

    Functions (all casadi.Function, SX-based):
    - residual(y, ydot, phi1, phi1dot, p) -> R (1+m): quasi-static balance [N; N·cm]
    - torque(y, ydot, phi1, phi1dot, p) -> T: actuator torque [N·cm]
    - step_residual(v, y0, phi0, phi1, h, p) -> G (1+m): implicit-Euler residual in v = ẏ_{n+1}
    - step_jacobian(v, y0, phi0, phi1, h, p) -> (G, dG/dv)
    - joints(y, phi1) -> P (2, n+1): joint and tip positions [cm]
    - element_forces(y, ydot, phi1, phi1dot, p) -> (r (2, 3n) [cm], f (2, 3n) [N/cm])
    y = (x [cm], q [rad] (m,)), p per :class:`ParamLayout`.
    """
    n_links: int
    layout: ParamLayout
    residual: ca.Function
    torque: ca.Function
    step_residual: ca.Function
    step_jacobian: ca.Function
    joints: ca.Function
    element_forces: ca.Function

    @property
    def ny(self) -> int:
        return self.n_links


def generalised_forces(problem: "Problem", g, gd, depth_scale):
    """The medium's generalised forces Q (2+m) on g = (x, φ1, q) at rates gd [N; N·cm], with
    the quadrature points r (list of (2,) [cm]) and their forces f (list of (2,) [N/cm])."""
    mech, med = problem.mechanism, problem.medium
    law = media.LAWS[med.law]                 # validated on load: a registered name
    Q = ca.SX.zeros(g.shape[0])
    rs, fs = [], []
    for r, t, nn, wds in kinematics.quadrature_points(g[0], g[1], g[2:], mech.link_length_cm):
        Jr = ca.jacobian(r, g)                # (2, 2+m)
        f = law.force(ca.mtimes(Jr, gd), t, nn, med.coefficients, mech)
        Q += wds * ca.mtimes(Jr.T, f)
        rs.append(r)
        fs.append(depth_scale * f)
    return depth_scale * Q, rs, fs


def build_actuated(problem: "Problem") -> ca.Function:
    """The fully actuated limb's balance (mechanism.actuation: all): every joint angle is
    prescribed, so only the body's speed is unknown, and each joint's motor supplies whatever
    balances the medium's torque on the chain beyond it::

        R_x = s Q_x + F_body(ẋ) = 0,   T_1 = −s Q_φ1,   T_{i+1} = −s Q_q_i   [N; N·cm]

    ``actuated(xdot, q, qdot, phi1, phi1dot, p) -> (R_x, T (1+m))``; p as :class:`ParamLayout`
    (its spring blocks unused: there are no springs)."""
    m = problem.mechanism.passive_joints
    layout = ParamLayout(m)
    xd, phi, phid = ca.SX.sym("xdot"), ca.SX.sym("phi1"), ca.SX.sym("phi1dot")
    q, qd = ca.SX.sym("q", m), ca.SX.sym("qdot", m)
    p = ca.SX.sym("p", layout.size)
    x = ca.SX.sym("x")                        # the forces do not depend on the body's position
    Q, _, _ = generalised_forces(problem, ca.vertcat(x, phi, q), ca.vertcat(xd, phid, qd),
                                 p[layout.slice("depth_scale")])
    Q = ca.substitute(Q, x, 0)
    drag = p[layout.slice("drag_N")]
    eb = problem.body.drag_smoothing_cm_s
    R = Q[0] - drag * xd / ca.sqrt(xd ** 2 + eb ** 2)
    return ca.Function("actuated", [xd, q, qd, phi, phid, p], [R, -Q[1:]],
                       ["xdot", "q", "qdot", "phi1", "phi1dot", "p"], ["R", "T"])


def build_model(problem: Problem) -> Model:
    """Build the CasADi model functions of ``problem`` (structure only; p carries the design)."""
    mech, des = problem.mechanism, problem.design
    n, m = mech.links, mech.passive_joints
    layout = ParamLayout(m)

    y = ca.SX.sym("y", 1 + m)
    yd = ca.SX.sym("ydot", 1 + m)
    phi = ca.SX.sym("phi1")
    phid = ca.SX.sym("phi1dot")
    p = ca.SX.sym("p", layout.size)
    P = {b: p[layout.slice(b)] for b in layout.BLOCKS + ("drag_N", "depth_scale")}

    x, q = y[0], y[1:]
    g = ca.vertcat(x, phi, q)                 # generalised coordinates
    gd = ca.vertcat(yd[0], phid, yd[1:])

    Q, rs, fs = generalised_forces(problem, g, gd, P["depth_scale"])

    tau = springs.SPRINGS[des.spring].torque(q, P, des)
    tau = tau + springs.fold_torque(q, np.deg2rad(mech.fold_limit_deg), mech.fold_stiffness,
                                    mech.fold_smoothing_rad)
    tau = tau + springs.damper_torque(yd[1:], P["damping"])
    eb = problem.body.drag_smoothing_cm_s
    f_body = -P["drag_N"] * yd[0] / ca.sqrt(yd[0] ** 2 + eb ** 2)

    R = ca.vertcat(Q[0] + f_body, Q[2:] + tau)
    T = -Q[1]
    args = [y, yd, phi, phid, p]
    names = ["y", "ydot", "phi1", "phi1dot", "p"]
    residual = ca.Function("residual", args, [R], names, ["R"])
    torque = ca.Function("torque", args, [T], names, ["T"])

    vv = ca.SX.sym("v", 1 + m)
    y0 = ca.SX.sym("y0", 1 + m)
    ph0 = ca.SX.sym("phi_prev")
    ph1 = ca.SX.sym("phi_next")
    h = ca.SX.sym("h")
    G = residual(y0 + h * vv, vv, ph1, (ph1 - ph0) / h, p)
    sargs = [vv, y0, ph0, ph1, h, p]
    snames = ["v", "y0", "phi_prev", "phi_next", "h", "p"]
    step_residual = ca.Function("step_residual", sargs, [G], snames, ["G"])
    step_jacobian = ca.Function("step_jacobian", sargs, [G, ca.jacobian(G, vv)], snames,
                                ["G", "dG_dv"])
    joints = ca.Function("joints", [y, phi],
                         [kinematics.joint_positions(x, phi, q, mech.link_length_cm)],
                         ["y", "phi1"], ["P"])
    element_forces = ca.Function("element_forces", args, [ca.horzcat(*rs), ca.horzcat(*fs)],
                                 names, ["r", "f"])
    return Model(n, layout, residual, torque, step_residual, step_jacobian, joints,
                 element_forces)


def structure_key(problem: "Problem") -> str:
    """Everything that shapes the symbolic model (not the numeric design carried by p): the key
    under which built functions are cached (:mod:`codesign.cache`)."""
    d = problem.to_dict()
    for k in ("k_plus", "k_minus", "damping", "theta_low_deg"):
        d["design"].pop(k)
    d["body"].pop("drag_N")
    d["medium"].pop("depth_scale")
    d.pop("simulation")
    d.pop("name")
    for k in ("power_fraction", "knots_deg"):  # the stroke's shape enters as φ1 on the grid
        d["stroke"].pop(k)
    return repr(d)
