"""Two figures of merit as a CasADi function of n variables, evaluated by Python code.

:class:`Figures` wraps ``evaluate(x) -> (F (2,), dF/dx (2, n), …)`` (extra items are ignored)
as a ``casadi.Callback`` with that Jacobian, and, when ``hessian(x) -> (2, n, n)`` is given, with
exact second derivatives as the Jacobian of the Jacobian (IPOPT's exact Hessian); without it
IPOPT needs ``hessian_approximation: limited-memory``. Used by the feasible path over the cycle
(:mod:`codesign.nlp.feasible_path`) and the fully actuated limb (:mod:`codesign.actuated`).
"""
from __future__ import annotations

import casadi as ca
import numpy as np


class Figures(ca.Callback):
    """F(x) (2,) with its Jacobian (module docstring).

    CasADi catches an exception raised in a callback and IPOPT takes it for a failed evaluation
    and shortens its step, so a programming error would pass for a hard trial point. The first
    exception of a solve is kept; :meth:`raise_error` (called by the owner after each solve)
    raises it."""

    def __init__(self, name: str, n: int, evaluate, hessian=None):
        ca.Callback.__init__(self)
        self.n, self.evaluate, self.hessian = n, evaluate, hessian
        self.error: BaseException | None = None
        self.construct(name, {"enable_fd": False})

    def guard(self, fn, *args):
        """fn(*args), keeping the first exception it raises (then re-raising it for CasADi)."""
        try:
            return fn(*args)
        except Exception as e:
            if self.error is None:
                self.error = e
            raise

    def raise_error(self) -> None:
        """Raise (and clear) the first exception an evaluation raised since the last call."""
        e, self.error = self.error, None
        if e is not None:
            raise RuntimeError(f"{self.name()}: an evaluation raised {type(e).__name__}: {e}") \
                from e

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2, 1)

    def eval(self, arg):
        return [self.guard(self.evaluate, arg[0].full().ravel())[0]]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _Jacobian(self, name, opts)          # kept alive with its parent
        return self._jac


class _Jacobian(ca.Callback):
    def __init__(self, fig: Figures, name, opts):
        ca.Callback.__init__(self)
        self.fig = fig
        self.construct(name, opts)

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.fig.n, 1) if i == 0 else ca.Sparsity.dense(2, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2, self.fig.n)

    def eval(self, arg):
        return [self.fig.guard(self.fig.evaluate, arg[0].full().ravel())[1]]

    def has_jacobian(self):
        return self.fig.hessian is not None

    def get_jacobian(self, name, inames, onames, opts):
        self._hess = _Hessian(self.fig, name, opts)
        return self._hess


class _Hessian(ca.Callback):
    """Second derivatives of the figures (the Jacobian of the Jacobian)."""

    def __init__(self, fig: Figures, name, opts):
        ca.Callback.__init__(self)
        self.fig = fig
        self.construct(name, opts)

    def get_n_in(self):
        return 3

    def get_n_out(self):
        return 2

    def get_sparsity_in(self, i):
        n = self.fig.n
        return [ca.Sparsity.dense(n, 1), ca.Sparsity.dense(2, 1), ca.Sparsity.dense(2, n)][i]

    def get_sparsity_out(self, i):
        n = self.fig.n
        return ca.Sparsity.dense(2 * n, n) if i == 0 else ca.Sparsity(2 * n, 2)

    def eval(self, arg):
        n = self.fig.n
        H = self.fig.guard(self.fig.hessian, arg[0].full().ravel())     # (2, n, n)
        return [H.transpose(1, 0, 2).reshape(2 * n, n), ca.DM(2 * n, 2)]


class Convexified(ca.Callback):
    """H ↦ H when H (n × n, symmetric) is positive definite, else V |Λ| Vᵀ (H = V Λ Vᵀ): the
    eigenvalue modification of Newton's method for nonconvex problems (Greenstadt 1967; Nocedal
    & Wright, *Numerical Optimization*, 2nd ed., §3.4). IPOPT's own remedy for an indefinite
    Hessian is δI added until the inertia is right, which damps every direction by the most
    negative curvature; here each direction keeps the size of its own curvature. At a local
    minimum whose Hessian is positive definite nothing changes, so Newton's local convergence
    stays. Never differentiated."""

    def __init__(self, name: str, n: int):
        ca.Callback.__init__(self)
        self.n = n
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n, self.n)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.n, self.n)

    def eval(self, arg):
        H = arg[0].full()
        lam, V = np.linalg.eigh(0.5 * (H + H.T))
        if not np.all(np.isfinite(lam)) or lam.min() > 0:
            return [arg[0]]
        return [ca.DM((V * np.abs(lam)) @ V.T)]


def convexified_hessian(x: ca.MX, p: ca.MX, f: ca.MX):
    """IPOPT's ``hess_lag`` for the NLP (x, p, f) without general constraints: the Hessian of
    σ f in x, exact (through the callbacks' second derivatives), then :class:`Convexified`.
    Returns the function and the callback (keep both alive with the solver)."""
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", 0)                 # IPOPT's signature: no constraints here
    conv = Convexified("convexified_hessian", x.numel())
    H = conv(ca.hessian(lam_f * f, x)[0])
    fun = ca.Function("hess_lag", [x, p, lam_f, lam_g], [ca.triu(H)],
                      ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return fun, conv
