"""Two figures of merit as a CasADi function of n variables, evaluated by Python code.

:class:`Figures` wraps ``evaluate(x) -> (F (2,), dF/dx (2, n), …)`` (extra items are ignored)
as a ``casadi.Callback`` with that Jacobian, and, when ``hessian(x) -> (2, n, n)`` is given, with
exact second derivatives as the Jacobian of the Jacobian (IPOPT's exact Hessian); without it
IPOPT needs ``hessian_approximation: limited-memory``. Used by the feasible path over the cycle
(:mod:`codesign.nlp.feasible_path`) and the fully actuated limb (:mod:`codesign.actuated`).
"""
from __future__ import annotations

import casadi as ca


class Figures(ca.Callback):
    """F(x) (2,) with its Jacobian (module docstring)."""

    def __init__(self, name: str, n: int, evaluate, hessian=None):
        ca.Callback.__init__(self)
        self.n, self.evaluate, self.hessian = n, evaluate, hessian
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2, 1)

    def eval(self, arg):
        return [self.evaluate(arg[0].full().ravel())[0]]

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
        return [self.fig.evaluate(arg[0].full().ravel())[1]]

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
        H = self.fig.hessian(arg[0].full().ravel())     # (2, n, n)
        return [H.transpose(1, 0, 2).reshape(2 * n, n), ca.DM(2 * n, 2)]
