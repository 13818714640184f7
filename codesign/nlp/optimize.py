"""Co-design of one periodic cycle: IPOPT over the design and the cycle's motion, verified.

What diverges, and what we do instead (measured on the reference problem, N = 400):

- A single full-space IPOPT solve (states, velocities and stiffnesses together) diverges with
  unscaled variables: the gRFT balance saturates in velocity, so at large trial velocities the
  constraint Jacobian loses rank and IPOPT runs the displacement to 1e29 (`Diverging_Iterates`,
  4 free k−). Scaling the design to [0, 1], scaling and bounding the velocities (see
  :mod:`codesign.nlp.cycle`) stops the divergence, but convergence stays erratic: 80–500+
  iterations depending on the start, some runs hitting the iteration limit.
- Feasible-path phase (``reduced``): IPOPT over the scaled design d only, with exact Hessians
  from second-order adjoints (limited-memory BFGS took 185 iterations for 4 variables; exact: 22).
  Every trial design's periodic cycle is solved exactly (damped sparse Newton on the cycle
  equations, from the nearest converged cycle; the simulator's limit cycle as fallback), and the
  gradients of Δx and ⟨T²⟩ come from one adjoint solve each with the same LU factors. Every
  iterate is a physical periodic motion, so nothing can run away.
- Simultaneous phase (``polish``): the full-space NLP over (w, d) with the exact Hessian, started
  from the feasible-path optimum with its multipliers (the adjoints) — IPOPT's own KKT test on
  the joint problem. Its return status is the status reported.
- Multistart (``codesign.multistart``): the landscape has several local optima (seen for 8 free
  stiffnesses from different starts: 4.79, 4.98 and 5.11 cm/cycle), so further seeded starting
  designs (Latin hypercube) are solved too and the best is polished, verified and returned.

Verification: the returned design is re-simulated by the forward simulator (a) from the NLP's
periodic state for one cycle and (b) from the straight start until the cycle repeats; it is
``verified`` only if Δx and ⟨T²⟩ of both agree with the NLP's within ``verify_rel_tol`` (1 %).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..problem import Problem
from ..simulate import limit_cycle, simulate
from .cycle import CycleEquations
from .design import DesignSpace

SUCCESS = ("Solve_Succeeded",)


@dataclass(frozen=True)
class Verification:
    from_nlp_state: dict      # Δx, ⟨T²⟩ of one simulated cycle from the NLP's q_0, rel. diffs
    from_straight: dict       # the same for the limit cycle from the straight start
    verified: bool
    message: str


@dataclass(frozen=True)
class CycleSolution:
    """Outcome of a co-design solve. ``success`` only when IPOPT reported Solve_Succeeded on the
    joint NLP *and* the design is verified by re-simulation."""
    success: bool
    status: str                   # IPOPT's return status of the joint (simultaneous) NLP
    message: str
    verified: bool
    design: dict                  # free variables (field units)
    design_full: dict             # k_plus, k_minus, theta_low_deg, damping per joint, as used
    cycle_displacement_cm: float
    torque_cost_N2cm2: float
    objective: str
    verification: Verification | None
    iterations: dict              # {"reduced": n, "polish": n, "total": n}
    wall_time_s: float
    steps_per_cycle: int
    history: dict                 # per outer iteration: objective, inf_pr, inf_du
    starts: tuple                 # per start: design, Δx, status
    w: np.ndarray = field(repr=False)         # primal solution (cycle layout) ...
    d: np.ndarray = field(repr=False)         # ... and scaled design
    lam_g: np.ndarray = field(repr=False)     # multipliers of the joint NLP
    lam_x: np.ndarray = field(repr=False)
    space_names: tuple = ()
    F0: tuple = ()                            # objective scales' reference (warm starts reuse it)

    def summary(self) -> dict:
        v = self.verification
        return {
            "success": self.success, "status": self.status, "message": self.message,
            "verified": self.verified, "objective": self.objective, "design": self.design,
            "design_full": self.design_full, "cycle_displacement_cm": self.cycle_displacement_cm,
            "torque_cost_N2cm2": self.torque_cost_N2cm2,
            "verification": None if v is None else {
                "verified": v.verified, "message": v.message,
                "from_nlp_state": v.from_nlp_state, "from_straight": v.from_straight},
            "iterations": self.iterations, "wall_time_s": self.wall_time_s,
            "steps_per_cycle": self.steps_per_cycle, "starts": list(self.starts),
        }


# ----------------------------------------------------------------------------------------
class _Reduced:
    """Memoised exact cycle solves and adjoint gradients for the feasible-path phase."""

    def __init__(self, eq: CycleEquations, w0: np.ndarray, problem: Problem):
        self.eq, self.problem = eq, problem
        self.anchors = [(None, w0)]       # (d, converged w) pairs, newest last
        self.cache: dict = {}
        self.lus: dict = {}

    def _cycle(self, d):
        """The periodic cycle at d, from the nearest recent converged cycle; None when it does
        not solve or lies outside the joint NLP's bounds."""
        eq = self.eq
        recent = [a for a in self.anchors[-8:] if a[0] is not None]
        w_near = (min(recent, key=lambda a: np.linalg.norm(a[0] - d))[1] if recent
                  else self.anchors[0][1])
        w, _, _, lu = eq.solve_cycle(d, w_near)
        if lu is None:                     # fallback: simulate to the limit cycle, then Newton
            q0 = eq.layout.Y(w_near)[0]
            lc = limit_cycle(self.problem, steps_per_cycle=eq.N, y0=q0, p=eq.space.p_of(d),
                             max_cycles=200, tol=1e-6)
            if lc.last.success:
                w, _, _, lu = eq.solve_cycle(d, eq.guess_from_trajectory(lc.last.trajectory))
        if lu is None:
            return None
        self.anchors.append((np.array(d), w))
        if not eq.within_bounds(w):          # outside the joint NLP's domain: not a candidate
            return None
        return w, lu

    def eval(self, d):
        key = np.asarray(d, float).tobytes()
        if key not in self.cache:
            out = self._cycle(np.asarray(d, float))
            if out is None:
                self.cache[key] = (np.full(2, np.nan), np.full((2, len(d)), np.nan), None, None)
            else:
                w, lu = out
                F, grad, lam = self.eq.reduced(d, w, lu)
                self.cache[key] = (F, grad, lam, w)
                self.lus[key] = lu
            if len(self.cache) > 64:
                old = next(iter(self.cache))
                self.cache.pop(old)
                self.lus.pop(old, None)
        return self.cache[key]


    def hessian(self, d):
        """(2, nd, nd) exact Hessians of the figures in scaled d (second-order adjoints)."""
        key = ("H", np.asarray(d, float).tobytes())
        if key not in self.cache:
            F, g0, lam, w = self.eval(d)
            nd = len(d)
            if w is None:
                H = np.full((2, nd, nd), np.nan)
            else:
                lu = self.lus[np.asarray(d, float).tobytes()]
                H = self.eq.reduced_hessian(np.asarray(d, float), w, lu, lam)
            self.cache[key] = H
        return self.cache[key]


class _FiguresCB(ca.Callback):
    """(Δx, ⟨T²⟩)(d) through exact cycle solves, with an adjoint Jacobian."""

    def __init__(self, red: _Reduced, nd: int):
        ca.Callback.__init__(self)
        self.red, self.nd = red, nd
        self.construct("cycle_figures", {"enable_fd": False})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.nd, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2, 1)

    def eval(self, arg):
        return [self.red.eval(np.asarray(arg[0]).ravel())[0]]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _FiguresJacCB(self.red, self.nd, name, opts)
        return self._jac


class _FiguresJacCB(ca.Callback):
    def __init__(self, red, nd, name, opts):
        ca.Callback.__init__(self)
        self.red, self.nd = red, nd
        self.construct(name, opts)

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.nd, 1) if i == 0 else ca.Sparsity.dense(2, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2, self.nd)

    def eval(self, arg):
        return [self.red.eval(np.asarray(arg[0]).ravel())[1]]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._hess = _FiguresHessCB(self.red, self.nd, name, opts)
        return self._hess


class _FiguresHessCB(ca.Callback):
    """Second derivatives of (Δx, ⟨T²⟩): exact, by second-order adjoints."""

    def __init__(self, red, nd, name, opts):
        ca.Callback.__init__(self)
        self.red, self.nd = red, nd
        self.construct(name, opts)

    def get_n_in(self):
        return 3

    def get_n_out(self):
        return 2

    def get_sparsity_in(self, i):
        return [ca.Sparsity.dense(self.nd, 1), ca.Sparsity.dense(2, 1),
                ca.Sparsity.dense(2, self.nd)][i]

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2 * self.nd, self.nd) if i == 0 else ca.Sparsity(2 * self.nd, 2)

    def eval(self, arg):
        H = self.red.hessian(np.asarray(arg[0]).ravel())          # (2, nd, nd)
        return [H.transpose(1, 0, 2).reshape(2 * self.nd, self.nd), ca.DM(2 * self.nd, 2)]


# ----------------------------------------------------------------------------------------
def _scales(F0):
    """Objective scaling: 1/|Δx| [1/cm] and 1/⟨T²⟩ [1/(N²·cm²)] of the starting design."""
    return 1.0 / max(abs(F0[0]), 0.1), 1.0 / max(abs(F0[1]), 1.0)


def _objective_parts(problem: Problem, xs, ts):
    """Scaled objective f(F) and constraint (g(F), bound) of the figure vector F = (Δx, ⟨T²⟩);
    xs, ts are the scales (numbers or symbols). Constraint: g(F) ≤ bound."""
    cs = problem.codesign
    if cs.objective == "max_displacement":
        f = lambda F: -F[0] * xs                                        # noqa: E731
        g = (lambda F: F[1] * ts, cs.torque_budget_N2cm2) \
            if cs.torque_budget_N2cm2 is not None else None
    else:
        f = lambda F: F[1] * ts                                         # noqa: E731
        g = (lambda F: -F[0] * xs, -cs.min_displacement_cm if cs.min_displacement_cm is not None
             else None) if cs.min_displacement_cm is not None else None
    return f, g


def _reduced_phase(eq, red, problem, d0, F0, ipopt_opts, warm=None):
    """IPOPT over the scaled design only (feasible path); warm = (lam_x0, lam_g0) or None."""
    nd = eq.space.size
    cb = _FiguresCB(red, nd)
    D = ca.MX.sym("d", nd)
    F = cb(D)
    xs, ts = _scales(F0)
    f, g = _objective_parts(problem, xs, ts)
    nlp = {"x": D, "f": f(F)}
    ubg = []
    if g is not None:
        nlp["g"] = g[0](F)
        ubg = [_bound(problem, F0)]
    opts = {"show_eval_warnings": False,
            "ipopt": {"tol": 1e-9, "acceptable_tol": 1e-7, "max_iter": 200, "print_level": 0,
                      "sb": "yes",
                      "mu_init": 1e-3, "nlp_scaling_method": "none", **ipopt_opts},
            "print_time": False}
    if warm is not None:
        opts["ipopt"].update({"warm_start_init_point": "yes", "mu_init": 1e-6,
                              "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9})
    S = ca.nlpsol("reduced", "ipopt", nlp, opts)
    kw = dict(x0=d0, lbx=0.0, ubx=1.0)
    if warm is not None:
        kw.update(lam_x0=warm[0])
        if g is not None:
            kw.update(lam_g0=warm[1])
    if g is not None:
        kw.update(lbg=-np.inf, ubg=ubg)
    sol = S(**kw)
    st = S.stats()
    d = np.clip(np.asarray(sol["x"]).ravel(), 0.0, 1.0)
    lam_g = np.asarray(sol["lam_g"]).ravel() if g is not None else np.zeros(0)
    return d, st, lam_g, cb


_JOINT_SOLVERS: dict = {}


def _joint_solver(eq: CycleEquations, problem: Problem, ipopt_opts: dict):
    """The simultaneous NLP over x = (w, d) as an IPOPT solver, cached per structure.

    MX over the step function mapped on the grid (construction 0.5 s; an SX expansion with the
    exact Hessian took 12 s to build). Parameters: P = (p_fixed, 1/Δx scale, 1/⟨T²⟩ scale,
    constraint bound), so the same solver serves every numeric variant of the problem (body drag,
    depth, budget) — warm starts and Pareto sweeps reuse it.
    """
    from ..simulate import _structure_key
    cs = problem.codesign
    key = (_structure_key(problem), eq.space.names, eq.space.fields, eq.space.S.tobytes(),
           eq.space.lo.tobytes(), eq.space.hi.tobytes(), eq.space.to_p_units.tobytes(), eq.N,
           cs.objective, cs.torque_budget_N2cm2 is None, cs.min_displacement_cm is None,
           repr(sorted(ipopt_opts.items())))
    if key in _JOINT_SOLVERS:
        return _JOINT_SOLVERS[key]
    L, N, ny, nd = eq.layout, eq.N, eq.layout.ny, eq.space.size
    npar = eq.model.layout.size
    Y = ca.MX.sym("Y", ny, N + 1)
    Vs = ca.MX.sym("Vs", ny, N)
    D = ca.MX.sym("d", nd)
    Par = ca.MX.sym("par", npar + 3)
    p_fixed, xs, ts, bound = Par[:npar], Par[npar], Par[npar + 1], Par[npar + 2]
    val = ca.DM(eq.space.lo) + ca.DM(eq.space.hi - eq.space.lo) * D
    P = p_fixed + ca.mtimes(ca.DM(eq.space.S), ca.DM(eq.space.to_p_units) * val)
    G, T = eq.step.map(N)(Y[:, :-1], Y[:, 1:], Vs, ca.repmat(P, 1, N),
                          ca.DM(eq.phi[1:]).T, ca.DM(eq.rates).T)
    C = ca.vertcat(Y[0, 0], ca.vec(G), (Y[1:, N] - Y[1:, 0]))
    f, g = _objective_parts(problem, xs, ts)
    lifted = _lifted(problem)
    xparts = [ca.vec(Y), ca.vec(Vs), D]
    gexpr = [C]
    if lifted:
        # ⟨T²⟩ ≤ budget as a dense row makes CasADi's forward-mode Jacobian colour every column
        # (27 s per evaluation, measured); a running sum keeps every row sparse:
        # S_k − S_{k−1} − T_k²/N = 0, S_0 = 0, and ts S_N ≤ bound.
        Ssum = ca.MX.sym("S", N)
        xparts.append(Ssum)
        prev = ca.vertcat(0, Ssum[:-1])
        gexpr.append(Ssum - prev - (T ** 2).T / N)
        gexpr.append(ts * Ssum[-1] - bound)
        Fv = ca.vertcat(Y[0, N], Ssum[-1])
    else:
        Fv = ca.vertcat(Y[0, N], ca.sumsqr(T) / N)
        if g is not None:
            gexpr.append(g[0](Fv) - bound)
    x = ca.vertcat(*xparts)
    nlp = {"x": x, "p": Par, "f": f(Fv), "g": ca.vertcat(*gexpr)}
    opts = {"ipopt": {"tol": 1e-8, "max_iter": 300, "print_level": 0, "sb": "yes", "mu_init": 1e-6,
                      "warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
                      "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
                      "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9,
                      **ipopt_opts},
            "print_time": False}
    S = ca.nlpsol("cycle_nlp", "ipopt", nlp, opts)
    nx = x.shape[0]
    lbx = np.full(nx, -np.inf)
    ubx = np.full(nx, np.inf)
    qmask = np.tile(np.r_[False, np.ones(ny - 1, bool)], N + 1)
    lbx[:L.nY][qmask], ubx[:L.nY][qmask] = -eq.q_bound, eq.q_bound
    vb = np.tile(eq.vs_bound, N)
    lbx[L.nY:L.size], ubx[L.nY:L.size] = -vb, vb
    lbx[L.size:L.size + nd], ubx[L.size:L.size + nd] = 0.0, 1.0
    n_eq_all = eq.n_eq + (N if lifted else 0)
    lbg = np.r_[np.zeros(n_eq_all), [-np.inf] * (g is not None)]
    ubg = np.zeros(n_eq_all + (g is not None))
    _JOINT_SOLVERS[key] = (S, lbx, ubx, lbg, ubg, g is not None)
    return _JOINT_SOLVERS[key]


def _lifted(problem: Problem) -> bool:
    """Whether the joint NLP carries the running sum of T² (a ⟨T²⟩ budget constraint)."""
    cs = problem.codesign
    return cs.objective == "max_displacement" and cs.torque_budget_N2cm2 is not None


def _polish(eq, problem, w, d, lam_g0, lam_x0, F0, ipopt_opts, mu=None):
    """Simultaneous IPOPT from (w, d) with multipliers (of the cycle rows, the constraint row
    and the design bounds); returns w, d, stats, lam_g, lam_x (full, as IPOPT's)."""
    S, lbx, ubx, lbg, ubg, has_g = _joint_solver(eq, problem, ipopt_opts)
    xs, ts = _scales(F0)
    bound = _bound(problem, F0) if has_g else 0.0
    par = np.r_[eq.space.p_fixed, xs, ts, bound]
    x0 = np.concatenate([w, d])
    n = eq.layout.size + eq.space.size
    if _lifted(problem):
        T = eq.residual(w, d)[1]
        x0 = np.r_[x0, np.cumsum(T ** 2) / eq.N]
    if lam_g0.size != lbg.size or lam_x0.size != lbx.size:   # from the adjoints: expand
        mu_g = float(mu[0]) if mu is not None and len(mu) else 0.0
        lg = np.zeros(lbg.size)
        lg[:eq.n_eq] = lam_g0[:eq.n_eq]
        if _lifted(problem):
            lg[eq.n_eq:eq.n_eq + eq.N] = -mu_g * ts   # stationarity in the running sum
        if has_g:
            lg[-1] = mu_g
        lx = np.zeros(lbx.size)
        lx[:n] = lam_x0[:n]
        lam_g0, lam_x0 = lg, lx
    sol = S(x0=x0, p=par, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, lam_g0=lam_g0, lam_x0=lam_x0)
    st = S.stats()
    xopt = np.asarray(sol["x"]).ravel()
    return (xopt[:eq.layout.size], np.clip(xopt[eq.layout.size:n], 0, 1), st,
            np.asarray(sol["lam_g"]).ravel(), np.asarray(sol["lam_x"]).ravel())


def _rel(a, b, floor=1e-12):
    return abs(a - b) / max(abs(b), floor)


def verify(problem: Problem, eq: CycleEquations, w, d, dx, T2, rel_tol: float) -> Verification:
    """Re-simulate design d (a) from the NLP's q_0 for one cycle, (b) from the straight start.
    Relative differences; the displacement's is relative to max(|Δx|, codesign.verify_floor_cm)."""
    fl = problem.codesign.verify_floor_cm
    p = eq.space.p_of(d)
    q0 = eq.layout.Y(w)[0]
    one = simulate(problem, steps_per_cycle=eq.N, cycles=1, y0=np.r_[0.0, q0[1:]], p=p)
    a = {"success": one.success}
    if one.success:
        a.update(cycle_displacement_cm=one.cycle_displacement_cm[0],
                 torque_cost_N2cm2=one.torque_cost_N2cm2,
                 rel_diff_displacement=_rel(one.cycle_displacement_cm[0], dx, fl),
                 rel_diff_torque_cost=_rel(one.torque_cost_N2cm2, T2))
    lc = limit_cycle(problem, steps_per_cycle=eq.N, p=p, max_cycles=300, tol=1e-7)
    b = {"success": lc.last.success, "converged": lc.converged, "cycles": lc.cycles,
         "message": lc.message}
    if lc.last.success:
        b.update(cycle_displacement_cm=lc.cycle_displacement_cm,
                 torque_cost_N2cm2=lc.torque_cost_N2cm2,
                 rel_diff_displacement=_rel(lc.cycle_displacement_cm, dx, fl),
                 rel_diff_torque_cost=_rel(lc.torque_cost_N2cm2, T2))
    ok_a = one.success and a["rel_diff_displacement"] <= rel_tol and \
        a["rel_diff_torque_cost"] <= rel_tol
    ok_b = lc.last.success and b["rel_diff_displacement"] <= rel_tol and \
        b["rel_diff_torque_cost"] <= rel_tol
    if ok_a and ok_b:
        msg = (f"re-simulation agrees: from the NLP state Δx {a['rel_diff_displacement']:.1e}, "
               f"⟨T²⟩ {a['rel_diff_torque_cost']:.1e}; from the straight start "
               f"Δx {b['rel_diff_displacement']:.1e}, ⟨T²⟩ {b['rel_diff_torque_cost']:.1e} "
               f"(relative, tolerance {rel_tol:g})")
    else:
        parts = []
        if not ok_a:
            parts.append("from the NLP state: " + (
                f"Δx differs by {a['rel_diff_displacement']:.2%}, ⟨T²⟩ by "
                f"{a['rel_diff_torque_cost']:.2%}" if one.success else one.message))
        if not ok_b:
            parts.append("from the straight start: " + (
                f"Δx {b['cycle_displacement_cm']:.4f} cm vs NLP {dx:.4f} cm "
                f"({b['rel_diff_displacement']:.2%}), ⟨T²⟩ {b['rel_diff_torque_cost']:.2%}; "
                f"{lc.message}" if lc.last.success else lc.message))
        msg = "NOT verified — " + "; ".join(parts)
    return Verification(a, b, ok_a and ok_b, msg)


def _design_full(problem: Problem, space: DesignSpace, d) -> dict:
    pr = problem.replace(**space.overrides(d))
    return {k: list(pr.joint_values(k)) for k in ("k_plus", "k_minus", "theta_low_deg",
                                                  "damping")}


def _starts(problem, space, d_user, rng):
    n = problem.codesign.multistart
    starts = [d_user]
    if n:
        # Latin hypercube in [0, 1]^nd, seeded
        u = (rng.permuted(np.tile(np.arange(n), (space.size, 1)), axis=1).T
             + rng.uniform(size=(n, space.size))) / n
        starts += list(u)
    return starts


def _coefficients(problem: Problem, F0):
    """f = a·F and g = b·F (joint-NLP scaling) for F = (Δx, ⟨T²⟩)."""
    xs, ts = _scales(F0)
    if problem.codesign.objective == "max_displacement":
        return np.array([-xs, 0.0]), np.array([0.0, ts])
    return np.array([0.0, ts]), np.array([-xs, 0.0])


def _bound(problem: Problem, F0) -> float:
    """Right-hand side of the scaled constraint b·F ≤ bound."""
    cs = problem.codesign
    xs, ts = _scales(F0)
    if cs.objective == "max_displacement":
        return cs.torque_budget_N2cm2 * ts
    return -cs.min_displacement_cm * xs


def _has_constraint(problem: Problem) -> bool:
    cs = problem.codesign
    return (cs.torque_budget_N2cm2 if cs.objective == "max_displacement"
            else cs.min_displacement_cm) is not None


def solve(problem: Problem, *, free=None, warm_start: dict | None = None,
          progress=None) -> CycleSolution:
    """Co-design ``problem``: choose the free design variables and the periodic cycle.

    free : override ``problem.codesign.free``. warm_start : a loaded solution (see
    :func:`codesign.nlp.io.load_solution`) with the same free variables and grid: its design,
    cycle and design-bound multipliers start the feasible-path phase (IPOPT warm-start options),
    with no multistart; the joint NLP then starts from that phase's optimum as usual.
    progress(msg) : called with one-line progress messages.
    """
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    cs = problem.codesign
    space = DesignSpace.from_problem(problem, free)
    eq = CycleEquations(problem, space, cs.steps_per_cycle)
    N = eq.N
    ipopt_opts = dict(cs.ipopt)
    has_g = _has_constraint(problem)
    red_iters = 0

    if warm_start is not None:
        if tuple(warm_start["space_names"]) != space.names or int(warm_start["N"]) != N:
            raise ValueError(f"warm start: the solution has free variables "
                             f"{list(warm_start['space_names'])} on {int(warm_start['N'])} "
                             f"steps/cycle; this solve has {list(space.names)} on {N}")
        d_user = np.clip(np.asarray(warm_start["d"], float), 0, 1)
        w_init = np.asarray(warm_start["w"], float)
        F0 = np.asarray(warm_start["F0"], float)      # keep the earlier solve's scaling
        starts = [d_user]
        nd = space.size
        lx, lg = np.asarray(warm_start["lam_x"], float), np.asarray(warm_start["lam_g"], float)
        # the saved constraint multiplier only if the saved solve had the same constraint row
        lg_c = lg[-1:] if (has_g and lg.size > eq.n_eq) else np.zeros(1)
        lxd = lx[eq.layout.size:eq.layout.size + nd]     # the design-bound multipliers
        red_warm = (lxd, lg_c if has_g else None) if lxd.size == nd else None
        say("warm start: the saved design, cycle and multipliers start the feasible-path phase")
    else:
        d_user = space.start(problem)
        say(f"limit cycle of the starting design ({N} steps/cycle)")
        lc = limit_cycle(problem, steps_per_cycle=N, p=space.p_of(d_user), max_cycles=300,
                         tol=1e-8)
        if not lc.last.success:
            return _failure(problem, space, eq, "initial_simulation_failed", lc.message, t0)
        w_init = eq.guess_from_trajectory(lc.last.trajectory)
        F0 = None
        red_warm = None
        starts = _starts(problem, space, d_user, np.random.default_rng(cs.seed))
    red = _Reduced(eq, w_init, problem)
    F_start = red.eval(d_user)[0]
    if not np.all(np.isfinite(F_start)):
        return _failure(problem, space, eq, "initial_cycle_failed",
                        "the periodic cycle of the starting design did not solve, or lies outside "
                        "the joint NLP's bounds (|q| <= 180 deg, |body speed| <= 2x tip speed, "
                        "joint rates <= 12x the stroke rate)", t0)
    if F0 is None:
        F0 = F_start
    a, b = _coefficients(problem, F0)
    bound = _bound(problem, F0) if has_g else None
    results = []
    for i, ds in enumerate(starts):
        say(f"start {i + 1}/{len(starts)}: feasible-path IPOPT over {space.size} variables")
        d_opt, st, mu, _ = _reduced_phase(eq, red, problem, ds, F0, ipopt_opts,
                                          warm=red_warm if i == 0 else None)
        red_iters += st["iter_count"]
        F, grad, lam, w = red.eval(d_opt)
        viol = 0.0 if not has_g or not np.all(np.isfinite(F)) else max(0.0, b @ F - bound)
        results.append(dict(d=d_opt, F=F, grad=grad, lam=lam, w=w, mu=mu, viol=viol,
                            status=st["return_status"], iters=st["iter_count"],
                            hist=st.get("iterations", {}), start=space.as_dict(ds)))
        say(f"start {i + 1}: {st['return_status']} after {st['iter_count']} iterations, "
            f"Δx {F[0]:.4f} cm, ⟨T²⟩ {F[1]:.5g} N²·cm²")

    def rank(r):
        if r["w"] is None or not np.all(np.isfinite(r["F"])):
            return np.inf
        return a @ r["F"] + 1e3 * r["viol"]
    results.sort(key=rank)
    best = results[0]
    if best["w"] is None:
        return _failure(problem, space, eq, "reduced_failed",
                        "no start reached a solvable periodic cycle", t0)
    starts_out = [{"from": "warm start" if warm_start is not None else "start",
                   "start": r["start"], "design": space.as_dict(r["d"]),
                   "cycle_displacement_cm": float(r["F"][0]),
                   "torque_cost_N2cm2": float(r["F"][1]), "status": r["status"],
                   "iterations": r["iters"]} for r in results]
    w_best, d_best = best["w"], best["d"]
    # multipliers of the joint NLP from the adjoints: ∇f + J^T λ + μ ∇g = 0
    comb = a + (best["mu"][0] * b if has_g else 0.0)
    lam_g0 = np.r_[-(comb @ best["lam"]), best["mu"] if has_g else []]
    lam_x0 = np.r_[np.zeros(eq.layout.size), -(comb @ best["grad"])]
    history = {k: [float(x) for x in v] for k, v in best["hist"].items()
               if k in ("obj", "inf_pr", "inf_du")}

    say("simultaneous IPOPT on the joint NLP (exact Hessian)")
    w_opt, d_opt, st, lam_g, lam_x = _polish(eq, problem, w_best, d_best, lam_g0, lam_x0, F0,
                                             ipopt_opts, mu=best["mu"] if has_g else None)
    status = st["return_status"]
    C, T = eq.residual(w_opt, d_opt)
    dx, T2 = eq.figures(w_opt, T)
    iters = {"reduced": int(red_iters), "polish": int(st["iter_count"]),
             "total": int(red_iters + st["iter_count"])}
    say(f"joint NLP: {status} after {st['iter_count']} iterations; verifying by re-simulation")
    ver = verify(problem, eq, w_opt, d_opt, dx, T2, cs.verify_rel_tol)
    ok = status in SUCCESS and ver.verified
    if status not in SUCCESS:
        msg = (f"IPOPT did not converge on the joint NLP ({status}): not an optimum. "
               f"Re-simulation: {ver.message}")
    elif not ver.verified:
        msg = f"IPOPT converged but the design is {ver.message}"
    else:
        msg = f"optimal and verified: {ver.message}"
    return CycleSolution(
        success=ok, status=status, message=msg, verified=ver.verified,
        design=space.as_dict(d_opt), design_full=_design_full(problem, space, d_opt),
        cycle_displacement_cm=dx, torque_cost_N2cm2=T2, objective=cs.objective,
        verification=ver, iterations=iters, wall_time_s=time.perf_counter() - t0,
        steps_per_cycle=N, history=history, starts=tuple(starts_out), w=w_opt, d=d_opt,
        lam_g=lam_g, lam_x=lam_x, space_names=space.names, F0=tuple(map(float, F0)))


def warm_start_of(sol: CycleSolution) -> dict:
    """The warm-start dictionary of a solution in memory (what load_solution reads from disk)."""
    return {"w": sol.w, "d": sol.d, "lam_g": sol.lam_g, "lam_x": sol.lam_x,
            "F0": np.asarray(sol.F0, float), "N": sol.steps_per_cycle,
            "space_names": list(sol.space_names)}


def _failure(problem, space, eq, status, message, t0) -> CycleSolution:
    nan = math.nan
    return CycleSolution(False, status, message, False, {}, {}, nan, nan,
                         problem.codesign.objective, None, {"reduced": 0, "polish": 0,
                                                            "total": 0},
                         time.perf_counter() - t0, eq.N, {}, tuple(), np.zeros(0), np.zeros(0),
                         np.zeros(0), np.zeros(0), space.names)
