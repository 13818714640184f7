"""Feasible-path phase of the co-design: IPOPT over the scaled design d only.

Every trial design's periodic cycle is solved exactly (damped sparse Newton on the cycle
equations of :mod:`codesign.nlp.cycle`, from the nearest converged cycle; the simulator's limit
cycle as fallback), so every iterate is a physical periodic motion and nothing can run away. The
figures F(d) = (Δx, ⟨T²⟩) come with exact gradients (one adjoint solve each with the same LU
factors) and exact Hessians (second-order adjoints), exposed to IPOPT as CasADi callbacks; the
objective entry (:mod:`codesign.nlp.objectives`) is composed with them symbolically, so any
function of the figures gets exact derivatives by the chain rule.

IPOPT's Hessian of the Lagrangian comes by the chain rule through the figures
(:func:`codesign.nlp.callbacks.lagrangian_hessian`): one weighted sum Σ c_i ∇²F_i with c = ∂L/∂F,
one second-order adjoint per evaluation instead of one per figure (the 8-variable single
start's Hessians: 0.50 s for 31 instead of 0.89 s for 30, measured). Without general
constraints (no budget, no stroke rows) it is given with its negative curvature flipped
(:class:`codesign.nlp.callbacks.Convexified`, the eigenvalue modification of Newton's
method): the figures are not concave in the design, and IPOPT's own
remedy, δI added until the KKT matrix has the right inertia, reached δ = 5e4 and damped every
direction by the worst one. With constraints IPOPT's inertia correction stays: the flip would
change the Newton step along the constraints' tangent space too, where the exact reduced
Hessian is what converges (measured in ``_build``).

Measured on the reference problem (N = 400): limited-memory BFGS took 185 iterations for 4 free
k−, the exact Hessian 22. 8 free stiffnesses from k+ = 700, k− = 100: 59 iterations with IPOPT's
δI, 31 with the modified Hessian, the same optimum (5.107072 cm/cycle).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .. import interrupt
from ..simulate import limit_cycle
from .callbacks import Figures, lagrangian_hessian
from .cycle import CycleEquations


class FeasiblePath:
    """Memoised exact cycle solves and adjoint gradients for the feasible-path phase."""

    PROBE_CYCLES = 2       # simulated cycles before a fallback's first Newton attempt
    # Newton from the tangent predictor only when its residual ‖C‖_∞ is at most this (N·cm in
    # the balance rows, where a predicted cycle that cuts into the fold contact shows). The
    # 8-variable single start's 55 predictors, measured: of the 24 at or below 10 every one
    # converged, in at most 6 iterations; of the 31 above, 4 converged (in 9–14) and 27
    # stalled, 1.2 s in all. Above it the trial goes straight to the fallback.
    PREDICTOR_GIVE_UP = 10.0

    def __init__(self, eq: CycleEquations, w0: np.ndarray, problem, max_fallback_cycles=200,
                 fallback_budget_cycles=3000):
        self.eq, self.problem = eq, problem
        self.fallback_budget_cycles = fallback_budget_cycles   # all fallbacks of one start
        self.fallback_cycles = 0          # cycles simulated by fallbacks so far
        self.anchors = [(None, w0, None)]  # (d, converged w, dw/dd), newest last
        self.cache: dict = {}
        self.lus: dict = {}
        self.max_fallback_cycles = max_fallback_cycles
        self.fallbacks = 0                # trial designs whose cycle needed the simulator

    def _cycle(self, d):
        """The periodic cycle at d, by Newton from the nearest recent converged cycle moved along
        its tangent (w + dw/dd Δd, the implicit-function theorem's first-order predictor; not
        when its residual is above ``PREDICTOR_GIVE_UP``), else by the fallback from that
        cycle's state; None when it does not solve or lies outside the joint NLP's bounds."""
        eq = self.eq
        recent = [a for a in self.anchors[-8:] if a[0] is not None]
        d_near, w_near, dw = (min(recent, key=lambda a: np.linalg.norm(a[0] - d)) if recent
                              else self.anchors[0])
        w0 = w_near if dw is None else w_near + dw @ (d - d_near)
        w, _, _, lu = eq.solve_cycle(d, w0, give_up=self.PREDICTOR_GIVE_UP)
        if lu is None:                     # fallback: the simulator's cycles, then Newton
            w, lu = self._by_simulation(d, eq.layout.Y(w_near)[0])
        if lu is None:
            return None
        Jd = eq.jacobian(w, d)[3]
        self.anchors.append((np.array(d), w, -lu.solve(Jd) if Jd.size else None))
        if not eq.within_bounds(w):          # outside the joint NLP's domain: not a candidate
            return None
        return w, lu

    def _by_simulation(self, d, y0):
        """The simulator's cycles from state y0, then Newton on the periodic cycle from the last
        one: the physically reached orbit, where a design has more than one. Newton is tried
        after ``PROBE_CYCLES`` cycles (usually inside its basin by then: 36 fallbacks of the
        8-variable start simulated 182 cycles instead of 295, measured); if it fails, the cycle
        start is corrected by shooting (:meth:`_shoot`), and if that does not converge the
        simulation goes on until its cycle repeats (at most ``max_fallback_cycles``, and at
        most ``fallback_budget_cycles`` over all fallbacks of this start: a trial beyond that
        budget fails, so a start's cost is bounded)."""
        eq = self.eq
        if self.fallback_budget_cycles - self.fallback_cycles <= 0:
            return None, None             # the cost of a start is bounded: the trial fails
        self.fallbacks += 1
        problem, p = eq.space.with_stroke(self.problem, d), eq.space.p_of(d)
        done = 0
        for cap in (self.PROBE_CYCLES, self.max_fallback_cycles):
            left = min(cap - done, self.fallback_budget_cycles - self.fallback_cycles)
            if left <= 0:
                break
            lc = limit_cycle(problem, steps_per_cycle=eq.N, y0=y0, p=p, max_cycles=left,
                             tol=1e-6, chunk=min(left, 5))
            self.fallback_cycles += lc.cycles
            done += lc.cycles
            if not lc.last.success:
                return None, None
            w, _, _, lu = eq.solve_cycle(d, eq.guess_from_trajectory(lc.last.trajectory))
            if lu is not None or lc.converged:
                return w, lu
            if cap == self.PROBE_CYCLES:
                w, lu, n = self._shoot(d, problem, p, lc.last.trajectory)
                done += n
                if lu is not None:
                    return w, lu
            y0 = lc.last.trajectory.y[-1]
        return None, None

    SHOOTING_ITER = 8      # shooting corrections of a fallback before simulating on
    SHOOTING_TOL = 1e-8    # the cycle-start mismatch [rad] at which Newton takes over

    def _shoot(self, d, problem, p, traj):
        """Newton on the cycle-start state by shooting, from a simulated cycle (the last N steps
        of ``traj``) that satisfies every step equation but not periodicity: the cycle NLP's
        Newton step from it, (∂C/∂w) Δw = −C, has as its initial-state part Δy_0 the shooting
        correction ((∂q_N/∂q_0) − I) Δq_0 = −(q_N − q_0) (the other rows hold). Only y_0 + Δy_0
        is kept and one cycle simulated from it, so every iterate is a simulated cycle; the
        full-space step itself, applied to every state, leaves the basin at the fold contact,
        where the slowly settling fallbacks are (measured: a mismatch of 5e-2 rad fell to 6e-9
        in 4 corrections, where plain simulation took 67 cycles to repeat to 1e-6; from 1e-5
        rad Newton on the cycle still stalled). Newton on the cycle takes over once the
        mismatch is below ``SHOOTING_TOL`` (it then converges at once). Returns (w, lu, cycles
        simulated); lu is None when it did not converge (the mismatch grew, a step failed, or
        ``SHOOTING_ITER`` ran out)."""
        eq, L = self.eq, self.eq.layout
        w = eq.guess_from_trajectory(traj)
        gap = np.max(np.abs(L.Y(w)[-1, 1:] - L.Y(w)[0, 1:]))
        n = 0
        for _ in range(self.SHOOTING_ITER):
            if self.fallback_budget_cycles - self.fallback_cycles <= 0:
                break
            C, _, J, _, _ = eq.jacobian(w, d)
            try:
                dw = -eq.factor(J).solve(C)
            except RuntimeError:                 # singular: no shooting step
                break
            y0 = L.Y(w)[0] + L.Y(dw)[0]
            lc = limit_cycle(problem, steps_per_cycle=eq.N, y0=y0, p=p, max_cycles=1, chunk=1)
            self.fallback_cycles += 1
            n += 1
            if not lc.last.success:
                break
            w = eq.guess_from_trajectory(lc.last.trajectory)
            new_gap = np.max(np.abs(L.Y(w)[-1, 1:] - L.Y(w)[0, 1:]))
            if not new_gap < gap:                 # not contracting: simulate on instead
                break
            gap = new_gap
            if gap <= self.SHOOTING_TOL:
                w, _, _, lu = eq.solve_cycle(d, w)
                return w, lu, n
        return None, None, n

    def eval(self, d):
        interrupt.check()
        key = np.asarray(d, float).tobytes()
        if key not in self.cache:
            try:
                out = self._cycle(np.asarray(d, float))
            except np.linalg.LinAlgError:     # a numerical failure of this trial: no cycle
                out = None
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


    def hessian(self, d, weights):
        """Σ c_i ∇²F_i (nd, nd) of the figures in scaled d for weights c (2,): the exact
        Hessians' one combination IPOPT needs, from one second-order adjoint."""
        d = np.asarray(d, float)
        key = ("H", d.tobytes(), np.asarray(weights, float).tobytes())
        if key not in self.cache:
            F, g0, lam, w = self.eval(d)
            if w is None:
                H = np.full((len(d), len(d)), np.nan)
            else:
                H = self.eq.reduced_hessian(d, w, self.lus[d.tobytes()], lam, weights)
            self.cache[key] = H
        return self.cache[key]


class _Slot:
    """The FeasiblePath a cached solver's callbacks evaluate (set before each run)."""
    red: FeasiblePath | None = None


def _build(objective, nd: int, ipopt_opts: dict, warm: bool, lin=None):
    """The feasible-path IPOPT solver over d with parameters (figure scales (2), bound), its
    callbacks evaluating whichever FeasiblePath the returned slot holds; ``lin`` = the stroke's
    linear rows (A, lb, ub) (:meth:`DesignSpace.stroke_constraints`), ahead of the objective's
    constraint."""
    slot = _Slot()
    cb = Figures("cycle_figures", nd, lambda d: slot.red.eval(d),
                 weighted_hessian=lambda d, c: slot.red.hessian(d, c))
    D, P = ca.MX.sym("d", nd), ca.MX.sym("par", 3)
    F = cb(D)
    nlp = {"x": D, "p": P, "f": objective.cost(F, P[:2])}
    rows = [ca.mtimes(ca.DM(lin[0]), D)] if lin is not None else []
    if objective.constrained:
        rows.append(objective.constraint(F, P[:2]) - P[2])
    if rows:
        nlp["g"] = ca.vertcat(*rows)
    # bound_push/bound_frac: IPOPT moves a start within 1e-2 of a bound inside by default — a
    # start with k− = 2.48 of [0, 700] became 7.0, and the solve returned 5.107 cm/cycle from a
    # start worth 5.43; with 1e-6 it starts where it was asked to and reached 5.926 (measured).
    # bound_relax_factor 0: by default IPOPT relaxes [0, 1] by 1e-8 and ended at k+ = 1 + 9e-9;
    # clipped back, the design's gradient differed from the one IPOPT converged on by the
    # Hessian times 1e-8 (4.6e-7, measured), and the joint NLP spent an iteration (its Hessian
    # and two Jacobians: 1.1 s) repairing it. Unrelaxed, the answer is IPOPT's own iterate and
    # the joint NLP's KKT test passes at its start, with 0 iterations.
    # calc_lam_p off: the parameters' multipliers are not used, and CasADi's evaluation of them
    # after IPOPT warned "Failed to calculate multipliers" where a start ended at a failed trial
    opts = {"show_eval_warnings": False, "print_time": False, "calc_lam_p": False,
            "ipopt": {"tol": 1e-9, "acceptable_tol": 1e-7, "max_iter": 200, "print_level": 0,
                      "sb": "yes", "mu_init": 1e-3, "nlp_scaling_method": "none",
                      "bound_push": 1e-6, "bound_frac": 1e-6, "bound_relax_factor": 0.0,
                      **ipopt_opts}}
    if warm:
        opts["ipopt"].update({"warm_start_init_point": "yes", "mu_init": 1e-6,
                              "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9})
    # IPOPT's Hessian of the Lagrangian by the chain rule through the figures, with one
    # second-order adjoint per evaluation (callbacks.lagrangian_hessian); convexified only
    # without general constraints (module docstring): with the stroke's rows the 20-variable
    # co-design took 370 iterations (138 s) instead of 188 (46 s)
    n_g = nlp["g"].numel() if "g" in nlp else 0

    def lagrangian(Fs, par, sig, lam):           # the stroke's rows are linear in d
        L = sig * objective.cost(Fs, par[:2])
        if objective.constrained:
            L += lam[n_g - 1] * objective.constraint(Fs, par[:2])
        return L
    opts["hess_lag"], keep = lagrangian_hessian(cb, D, P, F, lagrangian, n_g,
                                                convexify="g" not in nlp)
    S = ca.nlpsol("reduced", "ipopt", nlp, opts)
    return S, slot, (cb, keep)


def run(eq: CycleEquations, red: FeasiblePath, objective, d0, scales, bound, ipopt_opts: dict,
        warm=None, cache=None):
    """IPOPT over the scaled design from d0; warm = (lam_x0, lam_g0) or None. The solver is
    built once per (objective, size, options) in ``cache`` (~0.45 s each).

    Returns (d, IPOPT stats, the objective constraint's multiplier (0 or 1,), the stroke
    rows' multipliers (n_lin,))."""
    import hashlib

    from ..cache import DEFAULT
    nd = eq.space.size
    lin = eq.stroke_rows
    n_lin = 0 if lin is None else lin[0].shape[0]
    lin_key = None if lin is None else hashlib.sha1(b"".join(
        np.ascontiguousarray(a).tobytes() for a in lin)).hexdigest()
    key = ("feasible_path", objective.name, nd, repr(sorted(ipopt_opts.items())),
           warm is not None, lin_key)
    S, slot, (cb, _) = (cache or DEFAULT).get(key, lambda: _build(objective, nd, ipopt_opts,
                                                                  warm is not None, lin))
    cb.error = None
    slot.red = red
    kw = dict(x0=d0, lbx=0.0, ubx=1.0, p=np.r_[scales, bound if bound is not None else 0.0])
    if warm is not None:
        kw.update(lam_x0=warm[0])
        if objective.constrained and warm[1] is not None:
            kw.update(lam_g0=np.r_[np.zeros(n_lin), warm[1]])
    if n_lin or objective.constrained:
        lbg = np.r_[lin[1] if n_lin else [], [-np.inf] * objective.constrained]
        ubg = np.r_[lin[2] if n_lin else [], [0.0] * objective.constrained]
        kw.update(lbg=lbg, ubg=ubg)
    try:
        sol = S(**kw)
    except RuntimeError:                      # CasADi wraps a Ctrl-C in a callback like this
        interrupt.check()
        cb.raise_error()
        raise
    finally:
        slot.red = None
    interrupt.check()                         # ... or swallows it and IPOPT returns
    cb.raise_error()                          # a programming error is not a hard trial point
    d = np.clip(sol["x"].full().ravel(), 0.0, 1.0)
    lam_all = sol["lam_g"].full().ravel() if (n_lin or objective.constrained) else np.zeros(0)
    # the objective's constraint (0 or 1), and the stroke rows' (for the joint NLP)
    return d, S.stats(), lam_all[n_lin:], lam_all[:n_lin]
