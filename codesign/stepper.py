"""Implicit-Euler step solvers over the model's ``step_residual`` / ``step_jacobian``.

One step solves G(v) = 0 for v = ẏ_{n+1} (see :mod:`codesign.model.assembly`).

Why damping. The granular law is rate-independent up to its smoothing ε, so G saturates in v
like a sign function; plain Newton on a saturating function overshoots and diverges from far
starts (it does on the very first step from rest, and at every stroke reversal). Each iteration
here therefore takes the Newton direction d = −J⁻¹G and the best of the step lengths
α ∈ {1, ½, ¼, 0.1, 0.03} by ‖G‖_∞ (a discrete line search: no branches, so it compiles).

Predictor. Quasi-static motion scales with the stroke rate, so the initial guess is the previous
velocity times the ratio of the new to the old stroke rate: exact for a rate-independent medium
across a reversal of a rigid stroke, and a good guess otherwise.

Fast block. ``NEWTON_ITERS`` iterations, each skipped (``Function.conditional``) once
‖G‖_∞ ≤ tol, form one step; ``mapaccum`` chains a block of steps into one compiled call. The
block reports each step's final ‖G‖_∞; the simulator accepts only steps at or below the tolerance.

Recovery (Python, same functions). Damped Newton with Armijo backtracking from several guesses;
then the step is split in two halves, recursively.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .compile import native
from .model import Model

NEWTON_ITERS = 25
LINE_SEARCH = (1.0, 0.5, 0.25, 0.1, 0.03)


def damped_newton_function(model: Model, tol: float, iters: int = NEWTON_ITERS) -> ca.Function:
    """``solve(v0, y0, phi_prev, phi_next, h, p) -> (v, ‖G(v)‖_∞)``: compiled-friendly damped Newton."""
    ny, npar = model.ny, model.layout.size
    v = ca.SX.sym("v", ny)
    r = ca.SX.sym("r")
    args = [ca.SX.sym("y0", ny), ca.SX.sym("phi_prev"), ca.SX.sym("phi_next"), ca.SX.sym("h"),
            ca.SX.sym("p", npar)]
    G, J = model.step_jacobian(v, *args)
    d = -ca.solve(J, G)
    best_v, best_r = v, ca.norm_inf(G)
    for alpha in LINE_SEARCH:
        vc = v + alpha * d
        rc = ca.norm_inf(model.step_residual(vc, *args))
        better = rc < best_r                  # NaN compares false: a NaN trial is never taken
        best_v = ca.if_else(better, vc, best_v)
        best_r = ca.if_else(better, rc, best_r)
    iterate = ca.Function("ie_newton_iter", [v, r] + args, [best_v, best_r])
    keep = ca.Function("ie_newton_keep", [v, r] + args, [v, r])
    switch = ca.Function.conditional("ie_newton_if", [iterate], keep)
    norm = ca.Function("ie_resnorm", [v] + args,
                       [ca.norm_inf(model.step_residual(v, *args))])

    V0 = ca.MX.sym("v0", ny)
    A = [ca.MX.sym("y0", ny), ca.MX.sym("phi_prev"), ca.MX.sym("phi_next"), ca.MX.sym("h"),
         ca.MX.sym("p", npar)]
    vv, rr = V0, norm(V0, *A)
    for _ in range(iters):
        vv, rr = switch(rr <= tol, vv, rr, *A)     # index 0 → iterate, 1 → keep (converged)
    return ca.Function("ie_solve", [V0] + A, [vv, rr],
                       ["v0", "y0", "phi_prev", "phi_next", "h", "p"], ["v", "res"])


@dataclass
class Stepper:
    """Step machinery of one model structure and tolerance (built once, reused)."""
    model: Model
    tol: float
    max_iter: int
    block: int
    block_function: ca.Function = field(init=False, repr=False)   # interpreted
    _fast: object = field(init=False, repr=False)                 # compiled (same graph)

    def __post_init__(self):
        mdl = self.model
        ny = mdl.ny
        solve = damped_newton_function(mdl, self.tol)
        z = ca.MX.sym("z", 2 * ny + 1)        # (y_n, v_n, stroke rate of step n)
        ph = ca.MX.sym("ph", 2)               # (φ1_n, φ1_{n+1})
        h = ca.MX.sym("h")
        p = ca.MX.sym("p", mdl.layout.size)
        y0, v0, rate0 = z[:ny], z[ny:2 * ny], z[2 * ny]
        rate = (ph[1] - ph[0]) / h
        guess = v0 * ca.if_else(rate0 != 0, rate / rate0, 1)
        v1, res = solve(guess, y0, ph[0], ph[1], h, p)
        y1 = y0 + h * v1
        T = mdl.torque(y1, v1, ph[1], rate, p)
        step = ca.Function("ie_step", [z, ph, h, p], [ca.vertcat(y1, v1, rate), ca.vertcat(res, T)])
        self.block_function = step.mapaccum("ie_block", self.block, [0], [0])
        self._fast = native(self.block_function)

    def fast_block(self, y0, v0, rate0, phis, h, p):
        """Run ``block`` steps; phis (2, block) = (φ1_n, φ1_{n+1}) per step.

        Returns y (block, ny), v (block, ny), residual norms (block,), torques (block,).
        """
        ny = self.model.ny
        Z, A = self._fast(np.concatenate([y0, v0, [rate0]]), phis, h, p)
        return Z[:ny].T, Z[ny:2 * ny].T, A[0], A[1]

    # -- recovery (Python loop over the same CasADi functions) ----------------------------
    def damped_newton(self, v0, y0, ph0, ph1, h, p):
        """Damped Newton with Armijo backtracking on ½‖G‖²; returns (v, ‖G‖_∞)."""
        f = self.model.step_jacobian
        v = np.array(v0, dtype=float)
        G, J = (np.asarray(a) for a in f(v, y0, ph0, ph1, h, p))
        G = G.ravel()
        for _ in range(self.max_iter):
            r = float(np.max(np.abs(G)))
            if r <= self.tol or not np.isfinite(r) or not np.all(np.isfinite(J)):
                return v, r                   # converged, or nothing sound to step with
            try:
                dv = np.linalg.solve(J, -G)
            except np.linalg.LinAlgError:
                try:
                    dv = np.linalg.lstsq(J, -G, rcond=None)[0]
                except np.linalg.LinAlgError:  # "SVD did not converge": a failed step
                    return v, r
            merit = 0.5 * G @ G
            alpha = 1.0
            while alpha >= 1e-4:              # a shorter step means Newton has stalled: stop
                vt = v + alpha * dv
                Gt, Jt = (np.asarray(a) for a in f(vt, y0, ph0, ph1, h, p))
                Gt = Gt.ravel()
                if 0.5 * Gt @ Gt <= (1 - 1e-4 * alpha) * merit:
                    break
                alpha *= 0.5
            else:
                return v, r
            v, G, J = vt, Gt, Jt
        return v, float(np.max(np.abs(G)))

    def robust_step(self, y0, v_guess, t0, h, p, stroke, depth=0, max_depth=8, vmax=None):
        """Solve the step [t0, t0 + h]; returns (y1, v1, T1, residual, how) or None.

        ``stroke(t)`` gives φ1 [rad]. Subdivided steps return the mean velocity (y1 − y0)/h
        and the torque at t0 + h. ``vmax`` (ny,): a root with a faster velocity is not a
        physical one (module docstring of :mod:`codesign.simulate`) and is not accepted.
        """
        ph0, ph1 = stroke(t0), stroke(t0 + h)
        for g in (v_guess, np.zeros_like(v_guess), -np.asarray(v_guess)):
            v, r = self.damped_newton(g, y0, ph0, ph1, h, p)
            if r <= self.tol and np.all(np.isfinite(v)) and (
                    vmax is None or np.all(np.abs(v) <= vmax)):
                y1 = y0 + h * v
                T = float(self.model.torque(y1, v, ph1, (ph1 - ph0) / h, p))
                return y1, v, T, r, "damped-newton"
        if depth >= max_depth:
            return None
        first = self.robust_step(y0, v_guess, t0, h / 2, p, stroke, depth + 1, max_depth, vmax)
        if first is None:
            return None
        ya, va, _, ra, _ = first
        second = self.robust_step(ya, va, t0 + h / 2, h / 2, p, stroke, depth + 1, max_depth,
                                  vmax)
        if second is None:
            return None
        y1, _, T1, r1, _ = second
        return y1, (y1 - y0) / h, T1, max(ra, r1), f"subdivided (depth {depth + 1})"
