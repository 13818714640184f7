"""Two figures of merit as a CasADi function of n variables, evaluated by Python code.

:class:`Figures` wraps ``evaluate(x) -> (F (2,), dF/dx (2, n), …)`` (extra items are ignored)
as a ``casadi.Callback`` with that Jacobian, and, when ``hessian(x) -> (2, n, n)`` is given, with
exact second derivatives as the Jacobian of the Jacobian (IPOPT's exact Hessian); without it
IPOPT needs ``hessian_approximation: limited-memory``. Used by the feasible path over the cycle
(:mod:`codesign.nlp.feasible_path`) and the fully actuated limb (:mod:`codesign.actuated`).

IPOPT needs only one combination of the figures' Hessians, that of its Lagrangian
L = σ f(F) + λᵀ g(F) (plus rows linear in x). By the chain rule

    ∇²ₓL = Σ_i (∂L/∂F_i) ∇²F_i + (∂F/∂x)ᵀ (∂²L/∂F²) (∂F/∂x),

so :func:`lagrangian_hessian` asks ``weighted_hessian(x, c) -> Σ_i c_i ∇²F_i`` (n × n) for the one
weighted sum, with c = ∂L/∂F: for the cycle that is one second-order adjoint instead of one
per figure.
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

    def __init__(self, name: str, n: int, evaluate, hessian=None, weighted_hessian=None):
        ca.Callback.__init__(self)
        self.n, self.evaluate, self.hessian = n, evaluate, hessian
        self.weighted_hessian = weighted_hessian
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


class _Dense(ca.Callback):
    """A never-differentiated callback with dense inputs and outputs of the given shapes."""

    def __init__(self, name: str, ins: list, outs: list):
        ca.Callback.__init__(self)
        self._ins, self._outs = ins, outs
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return len(self._ins)

    def get_n_out(self):
        return len(self._outs)

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(*self._ins[i])

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(*self._outs[i])


class WeightedHessian(_Dense):
    """(x, c) ↦ Σ_i c_i ∇²F_i(x) (n × n) from ``fig.weighted_hessian``; never differentiated."""

    def __init__(self, fig: Figures, name: str):
        self.fig = fig
        super().__init__(name, [(fig.n, 1), (2, 1)], [(fig.n, fig.n)])

    def eval(self, arg):
        H = self.fig.guard(self.fig.weighted_hessian, arg[0].full().ravel(),
                           arg[1].full().ravel())
        return [ca.DM(np.asarray(H, float))]


def lagrangian_hessian(fig: Figures, x: ca.MX, p: ca.MX, F: ca.MX, lagrangian, n_g: int,
                       convexify: bool):
    """IPOPT's ``hess_lag`` (x, p, σ, λ) for an NLP whose cost and constraints depend on x only
    through the figures F = fig(x), except for rows linear in x (module docstring).
    ``lagrangian(Fs, p, σ, λ)``: L as an expression in a figures symbol Fs. With ``convexify``
    the Hessian goes through :class:`Convexified`. Returns the function and the callbacks to
    keep alive with the solver."""
    Fs, sig, lam = ca.MX.sym("F", 2), ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
    L = lagrangian(Fs, p, sig, lam)
    c, H2 = ca.gradient(L, Fs), ca.hessian(L, Fs)[0]
    weights = ca.Function("lagrangian_weights", [Fs, p, sig, lam], [c, H2])
    c_x, H2_x = weights(F, p, sig, lam)
    wh = WeightedHessian(fig, f"{fig.name()}_weighted_hessian")
    J = ca.jacobian(F, x)
    H = wh(x, c_x) + ca.mtimes([J.T, H2_x, J])
    conv = None
    if convexify:
        conv = Convexified("convexified_hessian", x.numel())
        H = conv(H)
    fun = ca.Function("hess_lag", [x, p, sig, lam], [ca.triu(H)],
                      ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return fun, (wh, conv, weights)


class Convexified(_Dense):
    """H ↦ H when H (n × n, symmetric) is positive definite, else V |Λ| Vᵀ (H = V Λ Vᵀ): the
    eigenvalue modification of Newton's method for nonconvex problems (Greenstadt 1967; Nocedal
    & Wright, *Numerical Optimization*, 2nd ed., §3.4). IPOPT's own remedy for an indefinite
    Hessian is δI added until the inertia is right, which damps every direction by the most
    negative curvature; here each direction keeps the size of its own curvature. At a local
    minimum whose Hessian is positive definite nothing changes, so Newton's local convergence
    stays. Never differentiated."""

    def __init__(self, name: str, n: int):
        self.n = n
        super().__init__(name, [(n, n)], [(n, n)])

    def eval(self, arg):
        H = arg[0].full()
        lam, V = np.linalg.eigh(0.5 * (H + H.T))
        if not np.all(np.isfinite(lam)) or lam.min() > 0:
            return [arg[0]]
        return [ca.DM((V * np.abs(lam)) @ V.T)]
