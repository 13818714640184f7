"""The fully actuated limb (``mechanism.actuation: all``): the yardstick for passive compliance.

Every joint is driven. Joint 1 follows the problem's stroke φ1(t), as the compliant limb's does;
each distal joint i follows its own periodic cubic spline q_i(t) = B(t) c_i through K knots
(``mechanism.joint_knots``) at equally spaced phases, chosen by the optimiser within
|q_i| ≤ fold limit at every grid point. There are no springs. With every angle prescribed, the
quasi-static balance (:func:`codesign.model.assembly.build_actuated`) leaves only the body's
speed unknown, one equation per step of the stroke's grid (implicit Euler, as for the compliant
limb):

    R_x(v_k, q_k, (q_k − q_{k−1})/h_k, φ1_k, (φ1_k − φ1_{k−1})/h_k) = 0,   k = 1..N,

and each motor supplies T_{j,k} = −s Q_j (joint 1 and every distal joint). Figures: the
displacement per cycle Δx = Σ h_k v_k [cm] and the torque cost summed over the motors
⟨ΣT²⟩ = Σ_k (h_k/T) Σ_j T_{j,k}² [N²·cm²] — for the compliant limb the same sum has only the
proximal motor's term, so the two costs measure the same thing: what the motors supply.

The NLP over the knots c — maximise Δx, or maximise Δx with ⟨ΣT²⟩ ≤ budget (an ε-constraint
point) — is solved by IPOPT in the knots alone: for given c each step's speed v_k is found by
bisection (:meth:`ActuatedCycle.simulate`), its first derivatives by the implicit-function
theorem step by step (:meth:`ActuatedCycle.figures`) and its second by each step's reduced
Hessian along its balance (:meth:`ActuatedCycle.hessian`): IPOPT's exact Hessian. (Measured on
the reference, ``benchmarks/bench_actuated.py``: the chain of the maximum and four budgets in
0.48 of the limited-memory approximation's wall time, with more Δx at four of the five points;
with IPOPT's default bound push the limited-memory solves at 6 317 and 3 809 N²·cm² had
stopped at 400 iterations.) |q_i| ≤ fold limit
and |q̇_i| ≤ ``stroke.max_rate_deg_s`` (every motor has joint 1's rate limit) are linear rows at
every grid point. No periodicity constraint is needed: the splines are periodic and the balance
does not depend on the body's position. (A full-space NLP over knots, angles and speeds did not
converge in 500 iterations: measured.) Verification: IPOPT converged, the splines within their
rows, the budget held, the answer not worse than a feasible start, and the figures on the grid
with half the step within ``halving_tol``.
"""
from __future__ import annotations

import dataclasses
import time

import casadi as ca
import numpy as np

from .model import params_from_problem, stroke_grid
from .model.assembly import build_actuated
from .model.stroke import cycle_steps, spline_basis, stroke_rate
from .nlp.callbacks import Figures

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")   # IPOPT statuses taken as converged


@dataclasses.dataclass(frozen=True)
class ActuatedPoint:
    """One optimised motion of the fully actuated limb."""
    budget_N2cm2: float | None       # the ⟨ΣT²⟩ bound, None for unconstrained max Δx
    status: str
    success: bool
    verified: bool
    cycle_displacement_cm: float
    torque_cost_N2cm2: float         # ⟨ΣT²⟩ over every motor
    knots_deg: tuple                 # (m, K) the distal joints' knots [deg]
    message: str
    wall_time_s: float

    def row(self) -> dict:
        return {"budget_N2cm2": self.budget_N2cm2, "status": self.status,
                "success": self.success, "verified": self.verified,
                "cycle_displacement_cm": self.cycle_displacement_cm,
                "torque_cost_N2cm2": self.torque_cost_N2cm2, "message": self.message,
                "wall_time_s": self.wall_time_s,
                **{f"q{i + 2}_knots_deg[{j}]": v for i, r in enumerate(self.knots_deg)
                   for j, v in enumerate(r)}}


class ActuatedCycle:
    """The fully actuated cycle of ``problem`` on N steps: the IPOPT solver (built once) and
    the forward simulation of given splines."""

    def __init__(self, problem, N: int, K: int | None = None, hessian: str = "exact"):
        self.problem, self.N, self.hessian_mode = problem, int(N), hessian
        self.K = K = int(K or problem.mechanism.joint_knots)
        self.m = problem.mechanism.passive_joints
        self.fn = build_actuated(problem)
        self.p = params_from_problem(problem)
        self.phi = stroke_grid(problem, self.N, 1)[1]
        self.h = cycle_steps(problem.stroke, self.N)
        self.B = spline_basis(K, np.arange(self.N + 1) / self.N)   # (N+1, K), uniform phases
        self.D = (self.B[1:] - self.B[:-1]) / self.h[:, None]      # (N, K): q̇_k = D_k c
        st = problem.stroke
        omega = stroke_rate(st)
        self.rate_bound = np.deg2rad(st.rate_limit_deg_s)  # every motor: joint 1's limit
        self.q_bound = np.deg2rad(problem.mechanism.fold_limit_deg)
        self.vscale = 2 * omega * problem.mechanism.links * problem.mechanism.link_length_cm
        self.rows = self.linear_rows()
        self._solver, self._last, self._fine = None, (None, None), None

    # -- the splines on the grid ------------------------------------------------------------
    def angles(self, c):
        """q (N+1, m) [rad] of knots c (m, K) [rad] on the grid."""
        return self.B @ np.asarray(c, float).reshape(self.m, self.K).T

    def _step_args(self, Q, v):
        dq = np.diff(Q, axis=0) / self.h[:, None]
        rate = np.diff(self.phi) / self.h
        return (np.atleast_2d(v), Q[1:].T, dq.T, self.phi[1:][None, :], rate[None, :],
                np.repeat(self.p[:, None], self.N, axis=1))

    def simulate(self, c, tol: float = 1e-9):
        """Each step's balance R_x = 0 solved for v_k (the steps are independent: nothing
        depends on the body's position) by bisection on [−2σ, 2σ], σ = 2 ω n L: the medium and
        the body resist the body's speed, so R_x decreases in v_k and its root is bracketed.
        (Newton's method, safeguarded, took as long: the smoothed body drag makes R_x nearly
        kinked at v = 0, measured.) Returns (Δx [cm], ⟨ΣT²⟩ [N²·cm²], v, T, ok); the last
        answer is kept (the figures and the Hessian ask at the same knots)."""
        key = np.asarray(c, float).tobytes()
        if getattr(self, "_sim_last", (None,))[0] == key:
            return self._sim_last[1]
        if not hasattr(self, "_sim"):
            self._sim = self.fn.map(self.N)
        f = self._sim
        args = list(self._step_args(self.angles(c), np.zeros(self.N)))
        lo, hi = np.full(self.N, -2 * self.vscale), np.full(self.N, 2 * self.vscale)

        def R(v):
            args[0] = v[None, :]
            return np.asarray(f(*args)[0]).ravel()
        bracketed = (R(lo) > 0) & (R(hi) < 0)
        for _ in range(64):
            mid = 0.5 * (lo + hi)
            pos = R(mid) > 0
            lo, hi = np.where(pos, mid, lo), np.where(pos, hi, mid)
        v = 0.5 * (lo + hi)
        args[0] = v[None, :]
        Rv, T = (np.asarray(a) for a in f(*args))
        ok = bool(bracketed.all() and np.all(np.isfinite(Rv)) and np.max(np.abs(Rv)) <= tol)
        cost = float((self.h / self.h.sum()) @ np.sum(T ** 2, axis=0))
        self._sim_last = (key, (float(self.h @ v), cost, v, T, ok))
        return self._sim_last[1]

    # -- the figures and their gradients in the knots ------------------------------------------
    def _jac_fn(self):
        if not hasattr(self, "_jac"):
            ins = self.fn.mx_in()
            R, T = self.fn(*ins)
            outs = [R, T] + [ca.densify(ca.jacobian(e, ins[a])) for e in (R, T) for a in (0, 1, 2)]
            self._jac = ca.Function("actuated_jac", ins, outs).map(self.N)
        return self._jac

    def figures(self, c):
        """(Δx, ⟨ΣT²⟩) of knots c (m, K) [rad] and their gradients (2, m·K), joint-major: v_k by
        :meth:`simulate`, dv_k/dc = −(∂R_k/∂v_k)⁻¹ (∂R_k/∂q_k B_k + ∂R_k/∂q̇_k D_k) with
        D_k = (B_k − B_{k−1})/h_k (each step's balance is its own: the implicit-function theorem
        per step). None when a step's root was not found."""
        c = np.asarray(c, float).reshape(self.m, self.K)
        dx, cost, v, _, ok = self.simulate(c)
        if not ok:
            return None
        N, m = self.N, self.m
        args = list(self._step_args(self.angles(c), v))
        out = [np.asarray(a) for a in self._jac_fn()(*args)]
        _, T, Rv, Rq, Rqd, Tv, Tq, Tqd = out
        Rv, Rq, Rqd = Rv.ravel(), Rq.reshape(N, m), Rqd.reshape(N, m)         # per step
        n1 = m + 1
        Tv = Tv.reshape(n1, N).T                                          # (N, m+1)
        Tq = Tq.reshape(n1, N, m).transpose(1, 0, 2)                      # (N, m+1, m)
        Tqd = Tqd.reshape(n1, N, m).transpose(1, 0, 2)
        B, D = self.B[1:], self.D
        dv = -(Rq[:, :, None] * B[:, None, :] + Rqd[:, :, None] * D[:, None, :]) / \
            Rv[:, None, None]                                             # (N, m, K)
        g_dx = np.einsum("k,kij->ij", self.h, dv)
        dT = (Tv[:, :, None, None] * dv[:, None, :, :] + Tq[:, :, :, None] * B[:, None, None, :]
              + Tqd[:, :, :, None] * D[:, None, None, :])                  # (N, m+1, m, K)
        w = self.h / self.h.sum()
        g_cost = np.einsum("k,kl,klij->ij", 2 * w, T.T, dT)
        return np.array([dx, cost]), np.vstack([g_dx.ravel(), g_cost.ravel()])

    def _hess_fn(self):
        """Per step, the second derivatives of v_k and of Σ_j T_{j,k}² in z_k = (q_k, q̇_k) along
        the balance R_k = 0: for f(v(z), z) with R(v(z), z) = 0,
        d²f/dz² = Zᵀ (∇²f + μ ∇²R) Z with Z = [v_z; I], v_z = −R_z/R_v, μ = −f_v/R_v
        (∇² over (v, z)), the reduced Hessian of one equality constraint."""
        if not hasattr(self, "_hess"):
            ins = self.fn.sx_in()
            v, q, qd = ins[0], ins[1], ins[2]
            R, T = self.fn(*ins)
            y, z = ca.vertcat(v, q, qd), ca.vertcat(q, qd)
            C = ca.sumsqr(T)
            HR, gR = ca.hessian(R, y)
            HC, gC = ca.hessian(C, y)
            Rv, Rz = gR[0], gR[1:]
            Z = ca.vertcat((-Rz / Rv).T, ca.SX.eye(z.numel()))
            H_dx = Z.T @ ((-1 / Rv) * HR) @ Z
            H_c = Z.T @ (HC + (-gC[0] / Rv) * HR) @ Z
            self._hess = ca.Function("actuated_hess", ins, [H_dx, H_c]).map(self.N)
        return self._hess

    def hessian(self, c):
        """The Hessians (2, m·K, m·K) of (Δx, ⟨ΣT²⟩) in the knots c (joint-major): per step
        :meth:`_hess_fn`'s (2m × 2m) blocks taken to the knots through q_k = B_k c_i and
        q̇_k = D_k c_i, weighted h_k (Δx) and h_k/T (⟨ΣT²⟩). NaN where a step's root was not
        found."""
        c = np.asarray(c, float).reshape(self.m, self.K)
        n, m, N = self.m * self.K, self.m, self.N
        dx, cost, v, _, ok = self.simulate(c)
        if not ok:
            return np.full((2, n, n), np.nan)
        H = [np.asarray(a).reshape(2 * m, N, 2 * m).transpose(1, 0, 2)      # (N, 2m, 2m)
             for a in self._hess_fn()(*self._step_args(self.angles(c), v))]
        P = (self.B[1:], self.D)              # ∂q_k/∂c_i = B_k, ∂q̇_k/∂c_i = D_k (N, K)
        K = self.K
        out = []
        for Hk, w in zip(H, (self.h, self.h / self.h.sum())):
            G = np.zeros((m, m, K, K))
            for a in range(2):
                for b in range(2):
                    X = (w[:, None, None] * Hk[:, a * m:(a + 1) * m, b * m:(b + 1) * m])
                    Y = P[a][:, :, None] * P[b][:, None, :]                   # (N, K, K)
                    G += (X.reshape(N, m * m).T @ Y.reshape(N, K * K)).reshape(m, m, K, K)
            out.append(G.transpose(0, 2, 1, 3).reshape(n, n))
        return np.array(out)

    def _evaluate(self, c):
        """:meth:`figures` of the last c asked for, kept (IPOPT asks for the value and the
        Jacobian at the same point), NaN where a step's root was not found."""
        key = np.asarray(c, float).tobytes()
        if self._last[0] != key:
            out = self.figures(c)
            n = self.m * self.K
            self._last = (key, out if out is not None else
                          (np.full(2, np.nan), np.full((2, n), np.nan)))
        return self._last[1]

    def linear_rows(self):
        """(A, lb, ub): |q_i(t_k)| ≤ fold limit and |q̇_i| ≤ the motor's rate limit
        (``stroke.max_rate_deg_s``, joint 1's) at every grid point k = 1..N, as rows in the
        joint-major knots."""
        N, m, K = self.N, self.m, self.K
        blocks = []
        for M in (self.B[1:], self.D):
            A = np.zeros((N * m, m * K))
            for i in range(m):
                A[i * N:(i + 1) * N, i * K:(i + 1) * K] = M
            blocks.append(A)
        nq = N * m
        lb = np.r_[np.full(nq, -self.q_bound), np.full(nq, -self.rate_bound)]
        return np.vstack(blocks), lb, -lb

    def _build(self):
        """IPOPT over the knots: the figures through :meth:`figures` (a callback with its
        Jacobian; a limited-memory Hessian), the grid rows linear."""
        n = self.m * self.K
        exact = self.hessian_mode == "exact"
        self._cb = Figures("actuated_figures", n, self._evaluate,
                           self.hessian if exact else None)
        C, P = ca.MX.sym("c", n), ca.MX.sym("par", 2)          # (Δx scale, budget)
        F = self._cb(C)
        A, lb, ub = self.rows
        nlp = {"x": C, "p": P, "f": -F[0] * P[0], "g": ca.vertcat(ca.mtimes(ca.DM(A), C),
                                                                 F[1] - P[1])}
        opts = {"print_time": False, "show_eval_warnings": False,
                "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-7, "max_iter": 400,
                          "hessian_approximation": "exact" if exact else "limited-memory",
                          "nlp_scaling_method": "none",
                          # start where asked (a warm start, a motion to improve on): with
                          # IPOPT's default push of 1e-2 a re-solve from a feasible motion at
                          # 13.02 cm/cycle ended at 12.89 (measured)
                          "bound_push": 1e-6, "bound_frac": 1e-6}}
        self._solver = ca.nlpsol("actuated", "ipopt", nlp, opts)
        self._lbg, self._ubg = np.r_[lb, -np.inf], np.r_[ub, 0.0]

    def _feasible(self, c, cost, budget) -> bool:
        A, lb, ub = self.rows
        g = A @ np.asarray(c, float).ravel()
        return bool(np.all(g >= lb - 1e-6) and np.all(g <= ub + 1e-6)
                    and (budget is None or cost <= budget * (1 + 1e-6)))

    def _ipopt(self, budget, c0):
        ubg = self._ubg.copy()
        ubg[-1] = np.inf if budget is None else 0.0
        self._cb.error = None
        sol = self._solver(x0=np.asarray(c0, float).ravel(),
                           p=[1.0 / max(self.vscale * 0.01, 0.1),
                              0.0 if budget is None else float(budget)],
                           lbg=self._lbg, ubg=ubg)
        self._cb.raise_error()                # a programming error is not a hard trial point
        st = self._solver.stats()
        return sol["x"].full().ravel().reshape(self.m, self.K), st["return_status"], \
            int(st["iter_count"])

    def solve(self, budget=None, c0=None, halving_tol: float = 0.02, resolves: int = 3):
        """Max Δx, with ⟨ΣT²⟩ ≤ budget when given, from knots c0 (m, K) [rad] (default: the
        straight limb). Returns (ActuatedPoint, c).

        A converged solve is repeated from its own optimum, up to ``resolves`` times, while that
        raises Δx by more than 1e-4 (relative): IPOPT moves a start off its active rows (into
        the barrier's interior), which lets it leave a local optimum — from a converged 17.920
        cm/cycle the repeat reached 19.240 (reference, N = 400, measured). A repeat that ends
        lower, or does not converge, is discarded. An answer worse than a feasible start is
        reported as ``worse_than_seen``, not as an optimum."""
        t0 = time.perf_counter()
        if self._solver is None:
            self._build()
        c0 = np.zeros((self.m, self.K)) if c0 is None else np.asarray(c0, float)
        dx0, cost0, _, _, ok0 = self.simulate(c0)
        start_ok = ok0 and self._feasible(c0, cost0, budget)
        c, status, iters = self._ipopt(budget, c0)
        dx, cost, _, _, ok = self.simulate(c)
        ok_nlp = status in SUCCESS
        repeats = 0
        while ok_nlp and repeats < resolves:
            c2, status2, it2 = self._ipopt(budget, c)
            iters, repeats = iters + it2, repeats + 1
            dx2, cost2, _, _, ok2 = self.simulate(c2)
            better = (status2 in SUCCESS and ok2
                      and self._feasible(c2, cost2, budget) and dx2 > dx + 1e-4 * abs(dx))
            if not better:
                break
            c, dx, cost, ok = c2, dx2, cost2, ok2
        inside = self._feasible(c, 0.0, None)
        if self._fine is None:                        # the grid with half the step, once
            self._fine = ActuatedCycle(self.problem, 2 * self.N, self.K)
        dx2, cost2, _, _, ok2 = self._fine.simulate(c)
        halved = ok2 and abs(dx2 - dx) <= halving_tol * max(abs(dx), 0.1) and \
            abs(cost2 - cost) <= halving_tol * cost
        within = budget is None or cost <= budget * (1 + 1e-6)
        worse = start_ok and dx < dx0 - 1e-6 * max(abs(dx0), 1.0)
        if worse:
            status, ok_nlp = "worse_than_seen", False
        verified = bool(ok_nlp and ok and inside and halved and within)
        msg = (f"{status} after {iters} iterations ({1 + repeats} IPOPT solves); Δx {dx:.5f} cm, "
               f"⟨ΣT²⟩ {cost:.6g} N²·cm²; at half the step Δx {dx2:.5f} cm, ⟨ΣT²⟩ {cost2:.6g} "
               f"N²·cm² (tolerance {halving_tol:g})"
               + ("" if within else f"; ⟨ΣT²⟩ above the budget {budget:.6g}")
               + ("" if inside else "; a joint leaves its fold limit or rate bound")
               + (f"; its start, within every bound, had Δx {dx0:.5f} cm" if worse else ""))
        point = ActuatedPoint(None if budget is None else float(budget), status,
                              ok_nlp, verified, dx, cost,
                              tuple(tuple(float(v) for v in np.rad2deg(r)) for r in c),
                              msg if verified else "NOT verified — " + msg,
                              time.perf_counter() - t0)
        return point, c


def actuated_front(problem, budgets, N: int = 400, K: int | None = None, progress=None,
                   starts: int = 3, seed: int = 0):
    """The fully actuated family's front: max Δx per cycle at each ⟨ΣT²⟩ budget [N²·cm²]
    (sorted from the largest), warm-started along the chain, plus the unconstrained maximum
    first. The unconstrained maximum is the best of the straight limb and ``starts − 1`` seeded
    random splines (within ±90°). Returns the points, unconstrained first."""
    say = progress or (lambda msg: None)
    cyc = ActuatedCycle(problem.replace(**{"mechanism.actuation": "all"}), N, K)
    rng = np.random.default_rng(seed)
    best, best_c = None, None
    for s in range(max(1, starts)):
        c0 = None if s == 0 else rng.uniform(-np.pi / 2, np.pi / 2, (cyc.m, cyc.K))
        pt, c = cyc.solve(None, c0)
        say(f"fully actuated, start {s + 1}: {pt.status}, Δx {pt.cycle_displacement_cm:.4f} cm, "
            f"⟨ΣT²⟩ {pt.torque_cost_N2cm2:.6g} N²·cm²")
        if pt.success and (best is None or pt.cycle_displacement_cm > best.cycle_displacement_cm):
            best, best_c = pt, c
    points = [best] if best is not None else []
    c_prev = best_c
    for b in sorted(budgets, reverse=True):
        if best is not None and b >= best.torque_cost_N2cm2:
            continue                                  # the budget does not bind
        pt, c = cyc.solve(b, c_prev)
        if not pt.success:                            # a cold retry from the straight limb
            pt2, c2 = cyc.solve(b, None)
            if pt2.success:
                pt, c = pt2, c2
        say(f"fully actuated, ⟨ΣT²⟩ ≤ {b:.6g}: {pt.status}, Δx {pt.cycle_displacement_cm:.4f} cm")
        points.append(pt)
        if pt.success:
            c_prev = c
    return undominate(cyc, points, say=say)


def best_within(points, budget, above: float = -np.inf):
    """The verified point of largest Δx with ⟨ΣT²⟩ ≤ budget (to 1e-6) and Δx above ``above``
    [cm], or None: a motion at or below a cost is a candidate at that cost."""
    ok = [q for q in points if q.verified and q.torque_cost_N2cm2 <= budget * (1 + 1e-6)
          and q.cycle_displacement_cm > above]
    return max(ok, key=lambda q: q.cycle_displacement_cm) if ok else None


def undominate(cyc: ActuatedCycle, points: list, extra=(), say=None) -> list:
    """Budget points that a verified motion of lower or equal cost beats (a local optimum, a
    dent in the front) solved again from that motion's knots — it is feasible there, so the
    answer is at least as good or says ``worse_than_seen``; the better point is kept. ``extra``:
    further verified motions to compare with (the fraction's solve). Returns the points."""
    say = say or (lambda msg: None)
    out = list(points)
    seen = [*out, *extra]
    for i, p in enumerate(out):
        if p.budget_N2cm2 is None:
            continue
        q = best_within(seen, p.budget_N2cm2, above=p.cycle_displacement_cm + 1e-6)
        if q is None:
            continue
        pt, _ = cyc.solve(p.budget_N2cm2, np.deg2rad(np.asarray(q.knots_deg, float)))
        say(f"fully actuated, ⟨ΣT²⟩ ≤ {p.budget_N2cm2:.6g}: beaten by a motion at "
            f"{q.torque_cost_N2cm2:.6g} ({q.cycle_displacement_cm:.4f} cm); solved from it: "
            f"{pt.status}, Δx {pt.cycle_displacement_cm:.4f} cm")
        if pt.verified and pt.cycle_displacement_cm > p.cycle_displacement_cm:
            out[i] = pt
            seen.append(pt)
    return out


def displacement_at(cyc: ActuatedCycle, budget, starts=()):
    """The fully actuated limb's largest Δx per cycle at ⟨ΣT²⟩ ≤ budget: the best of solves
    on ``cyc`` from the straight limb and from each knot set in ``starts`` ((m, K) [deg])."""
    best = None
    for c0 in [None, *[np.deg2rad(np.asarray(s, float)) for s in starts]]:   # local solves
        pt, _ = cyc.solve(budget, c0)
        if pt.success and (best is None or pt.cycle_displacement_cm > best.cycle_displacement_cm):
            best = pt
    return best
