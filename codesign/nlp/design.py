"""The co-design variables: which design fields the NLP chooses, and their scaling.

Each free field becomes one variable (a scalar field in the problem: one uniform value for every
joint) or one per passive joint (a list field). The optimiser sees d ∈ [0, 1]^nd,

    value = lo + (hi − lo) d,

so a unit step means the same fraction of every range (the stiffness range is 700 N·cm/rad, the
velocities O(10)); without this scaling IPOPT's regularised steps mix units and diverge.
The parameter vector of the model is p(d) = p_fixed + S value with a 0/1 matrix S.

The stroke moves with two kinds of variable: the spline's knots (φ1 on the grid = B · knots,
linear) and the triangle's power fraction f, which moves the grid instead: on the
reversal-aligned grid of :mod:`codesign.model.stroke` the angles φ1_k = A k/(N/2) stay and the
step lengths h_k = f T/(N/2) (power) and (1 − f) T/(N/2) (recovery) are affine in f
(:meth:`DesignSpace.steps`); sampling the triangle on a fixed uniform grid instead makes the
figures zigzag in f. The rate limit A/(f T) ≤ max rate and A/((1 − f) T) ≤ max rate is a bound
on f; every step's rate is one of those two.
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
    over the cycle (:class:`codesign.model.ParamLayout`), ``phi`` (N+1,), the stroke angle
    φ1 at t_0..t_N [rad], and ``h`` (N,), the step lengths [s]; with their derivatives in the
    scaled design, ``dp_dd`` (npar, nd), ``dphi_dd`` (N+1, nd) and ``dh_dd`` (N, nd). The maps
    are affine in d (their second derivatives are zero, which the exact Hessians of
    :mod:`codesign.nlp.cycle` rely on)."""
    p: np.ndarray
    phi: np.ndarray
    dp_dd: np.ndarray
    dphi_dd: np.ndarray
    h: np.ndarray
    dh_dd: np.ndarray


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
    moves: str = "p"        # "p": a block of p; "stroke": the knots; "fraction": the triangle's f


FREE_FIELDS = {
    "design.k_plus": FreeField("k_plus", "N·cm/rad", 1.0, (0.0, 700.0)),
    "design.k_minus": FreeField("k_minus", "N·cm/rad", 1.0, (0.0, 700.0)),
    "design.damping": FreeField("damping", "N·cm·s/rad", 1.0, (0.0, 1.0)),
    "design.theta_low_deg": FreeField("theta_low", "deg", np.pi / 180, (-90.0, 0.0)),
    # the spline stroke's knots; their bounds are further limited to the problem's range_deg
    "stroke.knots_deg": FreeField("knots_deg", "deg", np.pi / 180, (-360.0, 360.0), "stroke"),
    # the triangle's share of the period on the power stroke; bounds further limited by the rate
    "stroke.power_fraction": FreeField("power_fraction", "-", 1.0, (0.05, 0.95), "fraction"),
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
    knots: tuple = ()       # indices of the variables that are stroke knots (in knot order)
    period_s: float = 1.0   # the stroke's period (phases of the grid)
    stroke_limits: tuple = (0.0, 0.0, 0.0)   # range lo, hi [rad] and rate limit [rad/s]
    fraction: int = -1      # index of the power-fraction variable, −1 when f is not free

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
        knots, fraction = [], -1
        st = problem.stroke
        for f in free:
            _check_free(f, spring, problem)
            spec = FREE_FIELDS[f]
            b_lo, b_hi = options.bounds[f]
            if spec.moves == "fraction":      # within the rate limit: A/(f T) ≤ max rate
                f_min = st.amplitude_deg / (st.period_s * st.rate_limit_deg_s)
                fraction = len(names)
                names.append(spec.block)
                fields.append(f)
                lo.append(max(b_lo, f_min))
                hi.append(min(b_hi, 1.0 - f_min))
                cols.append(np.zeros(layout.size))
                conv.append(1.0)
                uniform.append(True)
                if lo[-1] >= hi[-1]:
                    raise ProblemError(
                        f"stroke.max_rate_deg_s: {st.rate_limit_deg_s:g} deg/s leaves no power "
                        f"fraction within the bounds [{b_lo:g}, {b_hi:g}] (needs at least "
                        f"{2 * st.amplitude_deg / st.period_s:g} deg/s, the symmetric triangle)")
                continue
            if spec.moves == "stroke":        # one variable per knot, within the body's range
                r_lo, r_hi = max(b_lo, st.range_deg[0]), min(b_hi, st.range_deg[1])
                for j in range(len(st.knots_deg)):
                    knots.append(len(names))
                    names.append(f"{spec.block}[{j}]")
                    fields.append(f)
                    lo.append(r_lo)
                    hi.append(r_hi)
                    cols.append(np.zeros(layout.size))
                    conv.append(spec.to_p_units)
                uniform.append(False)
                continue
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
        limits = (np.deg2rad(st.range_deg[0]), np.deg2rad(st.range_deg[1]),
                  np.deg2rad(st.rate_limit_deg_s))
        return DesignSpace(tuple(names), tuple(fields), np.array(lo, float), np.array(hi, float),
                           S, np.array(conv, float), p, tuple(uniform), dict(spring.tied),
                           tuple(knots), float(st.period_s), limits, fraction)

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

    def _basis(self, t) -> np.ndarray:
        """(len(t), K) spline basis of the free knots on the grid t [rad per rad of knot]."""
        from ..model.stroke import spline_basis
        return spline_basis(len(self.knots), np.asarray(t, float) / self.period_s)

    def stroke_columns(self, t) -> np.ndarray:
        """dφ1(t_k)/dd (len(t), nd): how each variable moves the stroke on the grid t [s] —
        the spline basis times the knots' scaled range for knot variables (φ1 is linear in the
        knots), zeros for the variables that set p."""
        B = np.zeros((len(t), self.size))
        if self.knots:
            k = np.array(self.knots)
            B[:, k] = self._basis(t) * (self.to_p_units[k] * (self.hi - self.lo)[k])[None, :]
        return B

    def stroke_fixed(self, t, phi_problem) -> np.ndarray:
        """The part of φ1 on the grid t that d does not move: the problem's stroke, or with the
        knots free, the spline through the knots' lower bounds (φ1 = this + stroke_columns · d)."""
        if not self.knots:
            return np.asarray(phi_problem, float)
        k = np.array(self.knots)
        return self._basis(t) @ (self.to_p_units[k] * self.lo[k])

    def steps(self, stroke, N: int):
        """(h0, steps_B): the step lengths of the grid, h = h0 + steps_B · d [s] (affine in d).
        Fixed unless the power fraction is free; then the reversal-aligned grid of
        :mod:`codesign.model.stroke`, h_k = f T/(N/2) on the power stroke and (1 − f) T/(N/2) on
        the recovery, with f = lo + (hi − lo) d_f."""
        from ..model.stroke import cycle_steps, triangle_steps
        B = np.zeros((N, self.size))
        if self.fraction < 0:
            return cycle_steps(stroke, N), B
        i, n1, T = self.fraction, N // 2, stroke.period_s
        w = np.r_[np.full(n1, T / n1), np.full(N - n1, -T / (N - n1))]    # dh_k/df
        B[:, i] = w * (self.hi[i] - self.lo[i])
        return triangle_steps(self.lo[i], T, N), B

    def stroke_constraints(self, t, h):
        """(A, lb, ub): the stroke's limits at every grid point as linear rows in d —
        range lo ≤ φ1(t_k) ≤ hi for k = 0..N−1, and |φ1(t_{k+1}) − φ1(t_k)|/h_k ≤ the rate limit
        for k = 0..N−1 (the last step wraps to the next cycle). None when no knot is free (the
        power fraction's rate limit is its bounds)."""
        if not self.knots:
            return None
        t = np.asarray(t, float)
        B, f = self.stroke_columns(t), self.stroke_fixed(t, None)
        h = np.asarray(h, float)[:, None]
        lo, hi, rmax = self.stroke_limits
        R = (B[1:] - B[:-1]) / h
        fr = (f[1:] - f[:-1]) / h[:, 0]
        A = np.vstack([B[:-1], R])
        lb = np.r_[lo - f[:-1], -rmax - fr]
        ub = np.r_[hi - f[:-1], rmax - fr]
        return A, lb, ub

    def with_stroke(self, problem, d):
        """``problem`` with the stroke of design d (its knots; no other change). Not validated:
        an optimiser's point may sit a rounding error outside the range (lo + (hi − lo)·d at
        d = 1), or between knots at IPOPT's tolerance of a limit, which the NLP's stroke rows
        hold on its grid; the Stroke's constructor would refuse such a point, so its fields are
        copied past it (clipping the knots instead changed the solves' paths, measured)."""
        if not self.knots and self.fraction < 0:
            return problem
        import dataclasses
        st = problem.stroke
        new = object.__new__(type(st))
        for fld in dataclasses.fields(st):
            object.__setattr__(new, fld.name, getattr(st, fld.name))
        if self.knots:
            knots = tuple(float(v) for v in self.value(d)[np.array(self.knots)])
            object.__setattr__(new, "knots_deg", knots)
        if self.fraction >= 0:
            object.__setattr__(new, "power_fraction", float(self.value(d)[self.fraction]))
        return dataclasses.replace(problem, stroke=new)

    def start(self, problem) -> np.ndarray:
        """Scaled d of the problem's own design, clipped into the bounds."""
        p = params_from_problem(problem)
        val = []
        knots = list(problem.stroke.knots_deg or ())
        for j in range(self.size):
            if j in self.knots:
                val.append(knots[self.knots.index(j)])
                continue
            if j == self.fraction:
                val.append(problem.stroke.power_fraction)
                continue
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


def _check_free(f: str, spring, problem=None) -> None:
    """A one-line error when the spring type (or the stroke's shape) cannot free field ``f``."""
    if f not in FREE_FIELDS:
        raise ProblemError(f"--free {f}: must be one of {', '.join(FREE_FIELDS)}")
    if FREE_FIELDS[f].moves == "fraction":
        if problem is not None and problem.stroke.shape != "triangle":
            raise ProblemError(f"--free {f}: needs stroke.shape: triangle (a spline's timing "
                               f"is its knots: --free stroke.knots_deg)")
        return
    if FREE_FIELDS[f].moves == "stroke":
        if problem is not None and problem.stroke.shape != "spline":
            raise ProblemError(f"--free {f}: needs stroke.shape: spline with stroke.knots_deg "
                               f"(4 or more angles at equally spaced phases)")
        return
    if f in spring.tied:
        raise ProblemError(f"--free {f}: a {spring.name} spring ties it to {spring.tied[f]}; "
                           f"free {spring.tied[f]} ({f.split('.')[1]} follows it)")
    if f not in spring.free_fields:
        allowed = ", ".join(spring.free_fields)
        raise ProblemError(f"--free {f}: design.spring {spring.name} can free only {allowed}")
