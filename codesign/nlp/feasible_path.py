"""Feasible-path phase of the co-design: IPOPT over the scaled design d only.

Every trial design's periodic cycle is solved exactly (damped sparse Newton on the cycle
equations of :mod:`codesign.nlp.cycle`, from the nearest converged cycle; the simulator's limit
cycle as fallback), so every iterate is a physical periodic motion and nothing can run away. The
figures F(d) = (Δx, ⟨T²⟩) come with exact gradients (one adjoint solve each with the same LU
factors) and exact Hessians (second-order adjoints), exposed to IPOPT as CasADi callbacks; the
objective entry (:mod:`codesign.nlp.objectives`) is composed with them symbolically, so any
function of the figures gets exact derivatives by the chain rule.

Measured on the reference problem (N = 400): limited-memory BFGS took 185 iterations for 4 free
k−, the exact Hessian 22.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..simulate import limit_cycle
from .cycle import CycleEquations


class FeasiblePath:
    """Memoised exact cycle solves and adjoint gradients for the feasible-path phase."""

    def __init__(self, eq: CycleEquations, w0: np.ndarray, problem, max_fallback_cycles=200):
        self.eq, self.problem = eq, problem
        self.anchors = [(None, w0)]       # (d, converged w) pairs, newest last
        self.cache: dict = {}
        self.lus: dict = {}
        self.max_fallback_cycles = max_fallback_cycles
        self.fallbacks = 0                # trial designs whose cycle needed the simulator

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
            self.fallbacks += 1
            lc = limit_cycle(self.problem, steps_per_cycle=eq.N, y0=q0, p=eq.space.p_of(d),
                             max_cycles=self.max_fallback_cycles, tol=1e-6)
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

    def __init__(self, red: FeasiblePath, nd: int):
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
        return [self.red.eval(arg[0].full().ravel())[0]]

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
        return [self.red.eval(arg[0].full().ravel())[1]]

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
        H = self.red.hessian(arg[0].full().ravel())          # (2, nd, nd)
        return [H.transpose(1, 0, 2).reshape(2 * self.nd, self.nd), ca.DM(2 * self.nd, 2)]


def run(eq: CycleEquations, red: FeasiblePath, objective, d0, scales, bound, ipopt_opts: dict,
        warm=None):
    """IPOPT over the scaled design from d0; warm = (lam_x0, lam_g0) or None.

    Returns (d, IPOPT stats, constraint multipliers (0 or 1,))."""
    nd = eq.space.size
    cb = _FiguresCB(red, nd)
    D = ca.MX.sym("d", nd)
    F = cb(D)
    nlp = {"x": D, "f": objective.cost(F, scales)}
    if objective.constrained:
        nlp["g"] = objective.constraint(F, scales)
    opts = {"show_eval_warnings": False, "print_time": False,
            "ipopt": {"tol": 1e-9, "acceptable_tol": 1e-7, "max_iter": 200, "print_level": 0,
                      "sb": "yes", "mu_init": 1e-3, "nlp_scaling_method": "none", **ipopt_opts}}
    if warm is not None:
        opts["ipopt"].update({"warm_start_init_point": "yes", "mu_init": 1e-6,
                              "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9})
    S = ca.nlpsol("reduced", "ipopt", nlp, opts)
    kw = dict(x0=d0, lbx=0.0, ubx=1.0)
    if warm is not None:
        kw.update(lam_x0=warm[0])
        if objective.constrained and warm[1] is not None:
            kw.update(lam_g0=warm[1])
    if objective.constrained:
        kw.update(lbg=-np.inf, ubg=bound)
    sol = S(**kw)
    d = np.clip(sol["x"].full().ravel(), 0.0, 1.0)
    lam_g = sol["lam_g"].full().ravel() if objective.constrained else np.zeros(0)
    return d, S.stats(), lam_g
