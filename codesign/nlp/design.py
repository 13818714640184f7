"""The co-design variables: which design fields the NLP chooses, and their scaling.

Each free field becomes one variable (a scalar field in the problem: one uniform value for every
joint) or one per passive joint (a list field). The optimiser sees d ∈ [0, 1]^nd,

    value = lo + (hi − lo) d,

so a unit step means the same fraction of every range (the stiffness range is 700 N·cm/rad, the
velocities O(10)); without this scaling IPOPT's regularised steps mix units and diverge.
The parameter vector of the model is p(d) = p_fixed + S value with a 0/1 matrix S.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import ParamLayout, params_from_problem
from ..model.springs import SPRINGS
from ..validate import ProblemError


@dataclass(frozen=True)
class ModelInputs:
    """What a design sets in the model, named: ``p`` (npar,), the parameter vector constant
    over the cycle (:class:`codesign.model.ParamLayout`), and ``phi`` (N+1,), the stroke angle
    φ1 at t_0..t_N [rad]; with their derivatives in the scaled design, ``dp_dd`` (npar, nd) and
    ``dphi_dd`` (N+1, nd). Both maps are affine in d (their second derivatives are zero, which
    the exact Hessians of :mod:`codesign.nlp.cycle` rely on)."""
    p: np.ndarray
    phi: np.ndarray
    dp_dd: np.ndarray
    dphi_dd: np.ndarray


@dataclass(frozen=True)
class FreeField:
    """A design field the co-design may choose: the parameter block it sets, its unit, the
    factor from the field's unit to the model's (deg → rad) and its default bounds. Every
    field registered here sets a block of p; a field that varies along the cycle (the stroke)
    enters through the ``phi`` of :class:`ModelInputs` instead (its columns of dphi_dd)."""
    block: str
    unit: str
    to_p_units: float
    default_bounds: tuple


FREE_FIELDS = {
    "design.k_plus": FreeField("k_plus", "N·cm/rad", 1.0, (0.0, 700.0)),
    "design.k_minus": FreeField("k_minus", "N·cm/rad", 1.0, (0.0, 700.0)),
    "design.damping": FreeField("damping", "N·cm·s/rad", 1.0, (0.0, 1.0)),
    "design.theta_low_deg": FreeField("theta_low", "deg", np.pi / 180, (-90.0, 0.0)),
}


@dataclass(frozen=True)
class DesignSpace:
    """Free design variables of a problem: names, bounds [field units], and the map to p."""
    names: tuple            # e.g. ("k_minus[0]", …) or ("k_minus",) for a uniform value
    fields: tuple           # the dotted field of each variable
    lo: np.ndarray
    hi: np.ndarray
    S: np.ndarray           # (np, nd): p = p_fixed + S @ value_in_p_units
    to_p_units: np.ndarray  # (nd,): deg → rad for θ_low, 1 otherwise
    p_fixed: np.ndarray
    uniform: tuple          # per free field: True when one value sets every joint
    tied: dict = None        # fields that follow another ({"design.k_minus": "design.k_plus"})

    @property
    def size(self) -> int:
        return len(self.names)

    @staticmethod
    def from_problem(problem, options=None, free=None) -> "DesignSpace":
        """The design space of ``problem`` for ``options.free`` (or ``free``) within
        ``options.bounds``; a field the problem's spring type cannot free is an error."""
        from .options import SolveOptions
        options = options or SolveOptions()
        free = tuple(options.free if free is None else free)
        m = problem.mechanism.passive_joints
        layout = ParamLayout(m)
        p = params_from_problem(problem)
        spring = SPRINGS[problem.design.spring]
        names, fields, lo, hi, cols, conv, uniform = [], [], [], [], [], [], []
        for f in free:
            _check_free(f, spring)
            spec = FREE_FIELDS[f]
            b_lo, b_hi = options.bounds[f]
            sl = layout.slice(spec.block)
            is_uniform = not isinstance(getattr(problem.design, f.split(".")[1]), tuple)
            uniform.append(is_uniform)
            groups = [list(range(sl.start, sl.stop))] if is_uniform else [[j] for j in
                                                                          range(sl.start, sl.stop)]
            for gi, g in enumerate(groups):
                names.append(spec.block if is_uniform else f"{spec.block}[{gi}]")
                fields.append(f)
                lo.append(b_lo)
                hi.append(b_hi)
                col = np.zeros(layout.size)
                col[g] = 1.0
                cols.append(col)
                conv.append(spec.to_p_units)
                p[g] = 0.0
        S = np.column_stack(cols) if cols else np.zeros((layout.size, 0))
        return DesignSpace(tuple(names), tuple(fields), np.array(lo, float), np.array(hi, float),
                           S, np.array(conv, float), p, tuple(uniform), dict(spring.tied))

    # --- maps --------------------------------------------------------------------------
    def value(self, d):
        """Scaled d ∈ [0,1] → values in field units (N·cm/rad, deg, N·cm·s/rad)."""
        return self.lo + (self.hi - self.lo) * np.asarray(d)

    def scaled(self, value):
        return (np.asarray(value, float) - self.lo) / (self.hi - self.lo)

    def p_of(self, d):
        """Model parameter vector for scaled d (numeric or CasADi symbolic)."""
        import casadi as ca
        if isinstance(d, (ca.SX, ca.MX)):
            val = ca.DM(self.lo) + ca.DM(self.hi - self.lo) * d
            return ca.DM(self.p_fixed) + ca.mtimes(ca.DM(self.S), ca.DM(self.to_p_units) * val)
        return self.p_fixed + self.S @ (self.to_p_units * self.value(d))

    @property
    def dp_dd(self) -> np.ndarray:
        """∂p/∂d (npar, nd): p is affine in the scaled design."""
        return self.S * (self.to_p_units * (self.hi - self.lo))[None, :]

    def stroke_columns(self, t) -> np.ndarray:
        """dφ1(t_k)/dd (len(t), nd): how each variable moves the stroke on the grid t [s]. No
        registered field moves it yet (all set p): zeros."""
        return np.zeros((len(t), self.size))

    def inputs(self, d, t, phi0) -> ModelInputs:
        """The model inputs of scaled design d on the grid t with the problem's stroke phi0."""
        B = self.stroke_columns(t)
        return ModelInputs(self.p_of(d), np.asarray(phi0, float) + B @ np.asarray(d, float),
                           self.dp_dd, B)

    def start(self, problem) -> np.ndarray:
        """Scaled d of the problem's own design, clipped into the bounds."""
        p = params_from_problem(problem)
        val = []
        for j in range(self.size):
            idx = int(np.argmax(self.S[:, j]))
            val.append(p[idx] / self.to_p_units[j])
        return np.clip(self.scaled(val), 0.0, 1.0)

    def overrides(self, d) -> dict:
        """Dotted-field overrides that put scaled d into a problem (lists per joint)."""
        val = self.value(d)
        out: dict = {}
        for name, f, v in zip(self.names, self.fields, val):
            if "[" in name:
                out.setdefault(f, []).append(float(v))
            else:
                out[f] = float(v)
        for follower, leader in (self.tied or {}).items():
            if leader in out:
                out[follower] = out[leader]
        return out

    def as_dict(self, d) -> dict:
        return {n: float(v) for n, v in zip(self.names, self.value(d))}


def _check_free(f: str, spring) -> None:
    """A one-line error when the spring type cannot free field ``f``."""
    if f not in FREE_FIELDS:
        raise ProblemError(f"--free {f}: must be one of {', '.join(FREE_FIELDS)}")
    if f in spring.tied:
        raise ProblemError(f"--free {f}: a {spring.name} spring ties it to {spring.tied[f]}; "
                           f"free {spring.tied[f]} ({f.split('.')[1]} follows it)")
    if f not in spring.free_fields:
        allowed = ", ".join(spring.free_fields)
        raise ProblemError(f"--free {f}: design.spring {spring.name} can free only {allowed}")
