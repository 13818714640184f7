"""The simultaneous (joint) NLP over the cycle and the design, solved by IPOPT.

Variables, a named layout (:class:`JointLayout`): the cycle's states Y (ny × (N+1)), scaled
velocities Vs (ny × N), the scaled design d (nd), and — when the objective needs it
(:meth:`codesign.nlp.objectives.Objective.needs_torque_sum`) — a running sum S (N) of
(h_k/T) T_k². Constraints: the cycle equations C(w, d) = 0 of :mod:`codesign.nlp.cycle` (the
same CasADi step function the simulator's residual is built from), S_k − S_{k−1} − (h_k/T) T_k²
= 0 (S_0 = 0) when S is carried, the stroke's range and rate rows (knots free),
|T_k| ≤ ``stroke.max_torque_Ncm`` at every grid point when the problem sets a torque limit (the
feasible path does not see it: this stage is the one that holds it), and the objective's
inequality g(Δx, ⟨T²⟩) ≤ bound. Bounds: d ∈ [0, 1], the cycle's
|Vs| and |q| bounds of :class:`CycleEquations` (they keep trial points out of the saturated regime).

It is started from the feasible-path optimum with multipliers from the adjoints, so IPOPT's KKT
test on the full problem is the last word. With c = ∇_F(f + μ g) at the optimum (F the figures,
λ_i the adjoint of F_i, μ the constraint multiplier):

    cycle rows: −Σ_i c_i λ_i,   running-sum rows: −c_1,   design bounds: −Σ_i c_i dF_i/dd.

(A dense ⟨T²⟩ row made CasADi's forward-mode Jacobian colour every column: 27 s per
evaluation, measured; the running sum keeps every row sparse.)
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import interrupt
from ..model.assembly import structure_key
from .cycle import CycleEquations


@dataclass(frozen=True)
class JointLayout:
    """Blocks of the joint NLP's variable vector x = (vec Y, vec Vs, d[, S])."""
    ny: int
    N: int
    nd: int
    running_sum: bool

    @property
    def blocks(self) -> dict:
        sizes = {"Y": self.ny * (self.N + 1), "Vs": self.ny * self.N, "d": self.nd}
        if self.running_sum:
            sizes["S"] = self.N
        out, i = {}, 0
        for name, n in sizes.items():
            out[name] = slice(i, i + n)
            i += n
        return out

    @property
    def size(self) -> int:
        return list(self.blocks.values())[-1].stop

    def get(self, x, name):
        return x[self.blocks[name]]


@dataclass
class JointNLP:
    """A built IPOPT solver of the joint NLP with its bounds (one per problem structure)."""
    solver: ca.Function
    layout: JointLayout
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    n_cycle_rows: int


def joint_key(eq: CycleEquations, problem, objective, ipopt_opts: dict):
    s = eq.space
    return ("joint", structure_key(problem), s.names, s.fields, s.S.tobytes(), s.lo.tobytes(),
            s.hi.tobytes(), s.to_p_units.tobytes(), eq.N, eq.uniform, objective.name,
            repr(sorted(ipopt_opts.items())))


def build_joint(eq: CycleEquations, objective, ipopt_opts: dict) -> JointNLP:
    """The joint NLP as an IPOPT solver over MX (construction ~1.5–2.5 s; an SX expansion with
    the exact Hessian took 12 s). Parameters P = (p_fixed, figure scales (2), bound, the stroke
    φ1 on the grid, the grid's step lengths), so one solver serves every numeric variant of the
    problem (drag, depth, budget, the stroke's shape)."""
    N, ny, nd = eq.N, eq.layout.ny, eq.space.size
    npar = eq.model.layout.size
    lay = JointLayout(ny, N, nd, objective.needs_torque_sum())
    X = ca.MX.sym("x", lay.size)
    Y = ca.reshape(lay.get(X, "Y"), ny, N + 1)
    Vs = ca.reshape(lay.get(X, "Vs"), ny, N)
    D = lay.get(X, "d")
    Par = ca.MX.sym("par", npar + 3 + N + 1 + N)
    p_fixed, scales, bound = Par[:npar], Par[npar:npar + 2], Par[npar + 2]
    phi0 = Par[npar + 3:npar + 4 + N]                   # the problem's stroke on the grid
    h0 = Par[npar + 4 + N:]                             # and its step lengths
    val = ca.DM(eq.space.lo) + ca.DM(eq.space.hi - eq.space.lo) * D
    P = p_fixed + ca.mtimes(ca.DM(eq.space.S), ca.DM(eq.space.to_p_units) * val)
    B, Bh = eq.stroke_B, eq.steps_B           # the stroke's and the grid's (affine) maps
    PHI = phi0 + (ca.mtimes(ca.DM(B), D) if B.any() else 0)
    H = h0 + (ca.mtimes(ca.DM(Bh), D) if Bh.any() else 0)
    G, T = eq.step.map(N)(Y[:, :-1], Y[:, 1:], Vs, ca.repmat(P, 1, N), PHI[1:].T,
                          ((PHI[1:] - PHI[:-1]) / H).T, H.T)
    rows = [ca.vertcat(Y[0, 0], ca.vec(G), Y[1:, N] - Y[1:, 0])]
    if lay.running_sum:                       # ⟨T²⟩ = Σ (h_k/T) T_k² (the mean: uniform grid)
        S = lay.get(X, "S")
        inc = (T ** 2).T / N if eq.uniform else H / eq.period_s * (T ** 2).T
        rows.append(S - ca.vertcat(0, S[:-1]) - inc)
        F = ca.vertcat(Y[0, N], S[-1])
    else:
        F = ca.vertcat(Y[0, N], ca.sumsqr(T) / N if eq.uniform else
                       ca.dot(H / eq.period_s, (T ** 2).T))
    lin = eq.stroke_rows                   # the stroke's range and rate at every grid point
    if lin is not None:
        rows.append(ca.mtimes(ca.DM(lin[0]), D))
    t_max = eq.problem.stroke.max_torque_Ncm     # the motor's torque limit at every grid point
    if t_max is not None:
        rows.append(T.T)
    if objective.constrained:
        rows.append(objective.constraint(F, scales) - bound)
    nlp = {"x": X, "p": Par, "f": objective.cost(F, scales), "g": ca.vertcat(*rows)}
    warm = {k: 1e-9 for k in ("warm_start_bound_push", "warm_start_bound_frac",
                              "warm_start_slack_bound_push", "warm_start_slack_bound_frac",
                              "warm_start_mult_bound_push")}
    # calc_lam_p off: CasADi would evaluate the Lagrangian's gradient once more after IPOPT
    # (0.14 s of a 0.6 s polish, measured) for the parameters' multipliers, which are not used
    opts = {"print_time": False, "calc_lam_p": False,
            "ipopt": {"tol": 1e-8, "max_iter": 300, "print_level": 0, "sb": "yes",
                      "mu_init": 1e-6, "warm_start_init_point": "yes", **warm, **ipopt_opts}}
    solver = ca.nlpsol("cycle_nlp", "ipopt", nlp, opts)
    lbx, ubx = _variable_bounds(eq, lay)
    n_eq = eq.n_eq + (N if lay.running_sum else 0)
    lin_lb, lin_ub = (lin[1], lin[2]) if lin is not None else (np.zeros(0), np.zeros(0))
    n_t = 0 if t_max is None else N
    lbg = np.r_[np.zeros(n_eq), lin_lb, np.full(n_t, -(t_max or 0.0)),
                [-np.inf] * objective.constrained]
    ubg = np.r_[np.zeros(n_eq), lin_ub, np.full(n_t, t_max or 0.0),
                np.zeros(int(objective.constrained))]
    return JointNLP(solver, lay, lbx, ubx, lbg, ubg, eq.n_eq)


def _variable_bounds(eq: CycleEquations, lay: JointLayout):
    N, ny = eq.N, eq.layout.ny
    lbx, ubx = np.full(lay.size, -np.inf), np.full(lay.size, np.inf)
    qmask = np.tile(np.r_[False, np.ones(ny - 1, bool)], N + 1)
    yl, yu = np.full(qmask.size, -np.inf), np.full(qmask.size, np.inf)
    yl[qmask], yu[qmask] = -eq.q_bound, eq.q_bound
    b = lay.blocks
    lbx[b["Y"]], ubx[b["Y"]] = yl, yu
    vb = np.tile(eq.vs_bound, N)
    lbx[b["Vs"]], ubx[b["Vs"]] = -vb, vb
    lbx[b["d"]], ubx[b["d"]] = 0.0, 1.0
    return lbx, ubx


def initial_multipliers(nlp: JointNLP, eq: CycleEquations, c, lam, grad, mu, lam_lin=None):
    """(lam_g0, lam_x0) of the joint NLP from the feasible path's adjoints (module docstring);
    ``lam_lin``: the feasible path's multipliers of the stroke rows (the same rows here)."""
    lay = nlp.layout
    lam_g = np.zeros(nlp.lbg.size)
    lam_g[:nlp.n_cycle_rows] = -(c @ lam)
    start = nlp.n_cycle_rows
    if lay.running_sum:
        lam_g[nlp.n_cycle_rows:nlp.n_cycle_rows + eq.N] = -c[1]
        start += eq.N
    if lam_lin is not None and len(lam_lin) and eq.stroke_rows is not None:
        lam_g[start:start + len(lam_lin)] = lam_lin
    if mu is not None and len(mu):
        lam_g[-1] = float(mu[0])
    lam_x = np.zeros(lay.size)
    lam_x[lay.blocks["d"]] = -(c @ grad)
    return lam_g, lam_x


def solve_joint(nlp: JointNLP, eq: CycleEquations, w, d, scales, bound, lam_g0, lam_x0):
    """IPOPT on the joint NLP from (w, d) with multipliers; returns w, d, stats, lam_g, lam_x."""
    lay = nlp.layout
    x0 = np.zeros(lay.size)
    b = lay.blocks
    x0[:eq.layout.size] = w                  # Y then Vs, as in the cycle layout
    x0[b["d"]] = d
    if lay.running_sum:
        T = eq.residual(w, d)[1]
        x0[b["S"]] = (np.cumsum(T ** 2) / eq.N if eq.uniform else
                      np.cumsum(eq.weights(d) * T ** 2))
    par = np.r_[eq.space.p_fixed, scales, bound if bound is not None else 0.0, eq.phi0, eq.h0]
    try:
        sol = nlp.solver(x0=x0, p=par, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg,
                         lam_g0=lam_g0, lam_x0=lam_x0)
    except RuntimeError:                      # a Ctrl-C inside IPOPT, wrapped by CasADi
        interrupt.check()
        raise
    x = sol["x"].full().ravel()
    return (x[:eq.layout.size], np.clip(x[b["d"]], 0, 1), nlp.solver.stats(),
            sol["lam_g"].full().ravel(), sol["lam_x"].full().ravel())
