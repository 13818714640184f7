"""Objectives of the cycle co-design, one registry entry each.

An objective is a function of the cycle's figures F = (Δx [cm], ⟨T²⟩ [N²·cm²]) — displacement per
cycle and the mean squared actuator torque — to be *minimised*, optionally with one inequality
constraint g(F) ≤ bound whose right-hand side comes from a :class:`SolveOptions` field. Both are
written once, as plain expressions that work on numbers and on CasADi symbols alike, in *scaled*
figures (Δx·sx, ⟨T²⟩·st with sx = 1/|Δx₀|, st = 1/⟨T²⟩₀ of the starting design), so IPOPT sees
O(1) quantities. Nothing else in the solver knows which objective it runs:

- the feasible path (:mod:`codesign.nlp.feasible_path`) composes the entry with the exact
  figures F(d) and their exact derivatives;
- the joint NLP (:mod:`codesign.nlp.joint`) composes it with the figures of its own variables;
  when the entry is nonlinear in ⟨T²⟩ or constrains it, ⟨T²⟩ is carried by a running sum so that
  every Jacobian row and the Hessian stay sparse (detected symbolically, no flag).

Adding an objective is one :func:`register` call, e.g. Δx/√⟨T²⟩ below.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

FIGURES = ("cycle_displacement_cm", "torque_cost_N2cm2")


@dataclass(frozen=True)
class Objective:
    """A registered objective.

    cost(F, s) : scaled value to minimise, F = (Δx, ⟨T²⟩), s = (sx, st) the figure scales;
    constraint(F, s) : scaled g(F), held ≤ bound(value, s), value = options.<bound_option>.
    """
    name: str
    description: str
    cost: Callable
    constraint: Callable | None = None
    bound_option: str | None = None
    bound: Callable | None = None

    @property
    def constrained(self) -> bool:
        return self.constraint is not None

    def functions(self) -> ca.Function:
        """``(F, s, bound) -> (f, g − bound)`` as a CasADi function (g − bound = 0 if none)."""
        F, s, b = ca.SX.sym("F", 2), ca.SX.sym("s", 2), ca.SX.sym("b")
        g = self.constraint(F, s) - b if self.constrained else ca.SX(0)
        return ca.Function(f"objective_{self.name}", [F, s, b], [self.cost(F, s), g],
                           ["F", "s", "bound"], ["f", "g"])

    def needs_torque_sum(self) -> bool:
        """Whether the joint NLP must carry ⟨T²⟩ as a running sum: the constraint involves it, or
        the cost is nonlinear in it (a dense row or a dense Hessian otherwise)."""
        F, s = ca.SX.sym("F", 2), ca.SX.sym("s", 2)
        cost = self.cost(F, s)
        if ca.depends_on(ca.gradient(cost, F), F[1]) or ca.depends_on(ca.gradient(cost, F[1]), F):
            return True
        return self.constrained and ca.depends_on(self.constraint(F, s), F[1])

    def multipliers(self, F, s, bound: float, mu: float) -> np.ndarray:
        """∇_F (f + μ g) at F (2,): the weights of the figures' adjoints in the joint NLP's
        cycle multipliers (see :mod:`codesign.nlp.joint`)."""
        Fs, ss = ca.SX.sym("F", 2), ca.SX.sym("s", 2)
        expr = self.cost(Fs, ss) + (mu * self.constraint(Fs, ss) if self.constrained else 0)
        grad = ca.Function("grad", [Fs, ss], [ca.gradient(expr, Fs)])
        return np.asarray(grad(np.asarray(F, float), np.asarray(s, float))).ravel()

    def value(self, F, s, bound: float | None = None) -> tuple[float, float]:
        """(scaled cost, constraint violation ≥ 0) at numeric F."""
        F = np.asarray(F, float)
        f = float(self.cost(F, s))
        viol = 0.0 if not self.constrained else max(0.0, float(self.constraint(F, s)) - bound)
        return f, viol


OBJECTIVES: dict[str, Objective] = {}


def register(objective: Objective) -> Objective:
    OBJECTIVES[objective.name] = objective
    return objective


def get(name: str) -> Objective:
    """The registered objective ``name``; an unknown name raises ValueError listing the known."""
    if name not in OBJECTIVES:
        raise ValueError(f"objective: must be one of {', '.join(OBJECTIVES)}, got {name!r}")
    return OBJECTIVES[name]


register(Objective(
    "max_displacement", "maximise the displacement per cycle Δx",
    cost=lambda F, s: -F[0] * s[0]))
register(Objective(
    "min_torque_cost", "minimise the torque cost ⟨T²⟩",
    cost=lambda F, s: F[1] * s[1]))
register(Objective(
    "max_displacement_within_budget", "maximise Δx subject to ⟨T²⟩ ≤ torque_budget_N2cm2",
    cost=lambda F, s: -F[0] * s[0], constraint=lambda F, s: F[1] * s[1],
    bound_option="torque_budget_N2cm2", bound=lambda v, s: v * s[1]))
register(Objective(
    "min_torque_cost_for_displacement", "minimise ⟨T²⟩ subject to Δx ≥ min_displacement_cm",
    cost=lambda F, s: F[1] * s[1], constraint=lambda F, s: -F[0] * s[0],
    bound_option="min_displacement_cm", bound=lambda v, s: -v * s[0]))
register(Objective(
    "max_displacement_per_sqrt_torque", "maximise Δx / √⟨T²⟩ (displacement per unit r.m.s. "
    "torque; scaled by the start's)",
    cost=lambda F, s: -F[0] * s[0] / (F[1] * s[1]) ** 0.5))
