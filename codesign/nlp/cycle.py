"""One periodic locomotion cycle, transcribed with implicit Euler on the simulator's grid.

Unknowns (a named layout, :class:`CycleLayout`): the states Y = (x, q) at t_0..t_N (ny × (N+1))
and the scaled velocities Vs (ny × N), v_k = σ ∘ Vs_k with σ = (2 ω n L, 4ω, …, 4ω),
ω = 2A/T the stroke rate. The joint NLP bounds |Vs_x| ≤ 1 (the body no faster than twice the
appendage's tip speed), |Vs_q| ≤ 3 (joint rates ≤ 12ω) and |q| ≤ fold limit + 10° (the fold
contact of the model stops a joint at its limit; the bound is never active at a physical
cycle). Equations C(w, d) = 0:

    x_0 = 0
    Y_k − Y_{k−1} − h_k σ∘Vs_k = 0                     k = 1..N   (implicit Euler)
    R(Y_k, σ∘Vs_k, φ1_k, Δφ1_k/h_k, p(d)) = 0          k = 1..N   (quasi-static balance)
    q_N − q_0 = 0                                                 (periodicity)

These are exactly the simulator's step equations (same CasADi ``residual``), so at a fixed design
the solution is the simulator's limit cycle on the same grid. Figures: displacement per cycle
Δx = x_N [cm] and ⟨T²⟩ = Σ (h_k/T) T_k² [N²·cm²] (1/N Σ T_k² on a uniform grid). The grid is the
stroke's (:mod:`codesign.model.stroke`); its step lengths h_k are inputs of each step, and move
with the design when the triangle's power fraction is free.

The equations are evaluated step-wise: one SX function per step, mapped over the N steps and
compiled; its small dense Jacobian blocks are scattered into a sparse Jacobian (fixed pattern).
:meth:`CycleEquations.solve_cycle` finds the periodic cycle at a fixed design by damped Newton
(sparse LU); :meth:`CycleEquations.reduced` adds the gradients of the figures with respect to the
design by the adjoint of the same Jacobian (implicit-function theorem).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..cache import DEFAULT
from ..compile import native_map
from ..model import build_model, stroke_grid, structure_key
from ..model.stroke import stroke_rate
from .design import DesignSpace, ModelInputs


FOLD_MARGIN = np.deg2rad(10.0)   # the joint NLP's |q| bound beyond the fold limit [rad]


@dataclass(frozen=True)
class CycleLayout:
    """Index layout of w = (vec Y, vec Vs); Y column k at t_k, Vs column k−1 for step k."""
    ny: int
    N: int

    @property
    def nY(self) -> int:
        return self.ny * (self.N + 1)

    @property
    def size(self) -> int:
        return self.nY + self.ny * self.N

    def Y(self, w):
        return np.asarray(w[:self.nY]).reshape(self.N + 1, self.ny)

    def Vs(self, w):
        return np.asarray(w[self.nY:self.size]).reshape(self.N, self.ny)

    def y_index(self, k, i):
        return self.ny * k + i

    def v_index(self, k, i):                  # step k = 1..N
        return self.nY + self.ny * (k - 1) + i

    def pack(self, Y, Vs):
        return np.concatenate([np.asarray(Y).ravel(), np.asarray(Vs).ravel()])


class _CycleFunctions:
    """The compiled step functions of one structure (problem structure, grid, design-space
    shape); built once per :class:`codesign.cache.Cache` key, shared by CycleEquations."""

    def __init__(self, problem, space: DesignSpace, N: int):
        self.N = N
        self.model = model = build_model(problem)
        ny, m = model.ny, model.ny - 1
        self.layout = CycleLayout(ny, N)
        st = problem.stroke
        omega = stroke_rate(st)                  # the scale of stroke speeds: the triangle's
        reach = problem.mechanism.links * problem.mechanism.link_length_cm
        self.vscale = np.r_[2 * omega * reach, np.full(m, 4 * omega)]
        # bounds of the joint NLP: |ẋ| ≤ 2 × tip speed, |q̇| ≤ 12ω (soft distal joints reach
        # ~4.5ω); they only keep IPOPT's trial points out of the saturated regime. |q| is
        # stopped physically by the fold contact (model.springs); the bound sits FOLD_MARGIN
        # beyond it (a penetration of 10° would take K_f·0.17 rad = 870 N·cm at 5000 N·cm/rad)
        # and is never active at a physical cycle.
        self.vs_bound = np.r_[1.0, np.full(m, 3.0)]
        self.q_bound = np.deg2rad(problem.mechanism.fold_limit_deg) + FOLD_MARGIN
        npar = model.layout.size

        yp, y, vs = (ca.SX.sym(n, ny) for n in ("yp", "y", "vs"))
        p, ph, rt, h = (ca.SX.sym(n) if n != "p" else ca.SX.sym(n, npar)
                        for n in ("p", "ph", "rt", "h"))
        v = ca.DM(self.vscale) * vs

        def equations(ph, rt, h, p):          # step k: implicit Euler and the balance, torque
            # (h σ) ∘ Vs, not h (σ ∘ Vs): with h a constant CasADi folded h σ into one constant,
            # and the iterates of sensitive solves follow such last bits (measured)
            return (ca.vertcat(y - yp - (h * ca.DM(self.vscale)) * vs,
                               model.residual(y, v, ph, rt, p)),
                    model.torque(y, v, ph, rt, p))
        g, T = equations(ph, rt, h, p)
        ins = [yp, y, vs, p, ph, rt, h]
        self.step = ca.Function("cycle_step", ins, [g, T],
                                ["yp", "y", "vs", "p", "phi1", "rate", "h"], ["g", "T"])
        # the design reaches the step through the model inputs (design.ModelInputs): p, the
        # same at every step, with dp/dd (npar, nd); and u_k = (φ1_k, rate_k, h_k), per step,
        # with du_k/dd (3, nd), an input of each step. p, φ1 and h are affine in d; the rate
        # (φ1_k − φ1_{k−1})/h_k is too unless h moves (the power fraction), whose curvature
        # reduced_hessian adds.
        nd = space.size
        dp_dd = ca.DM(space.dp_dd)                                      # (npar, nd)
        du = ca.SX.sym("du", 3, nd)
        u = ca.vertcat(ph, rt, h)

        def d_of(expr):                       # ∂expr/∂d through p and the stroke
            return (ca.mtimes(ca.jacobian(expr, p), dp_dd)
                    + ca.mtimes(ca.jacobian(expr, u), du))
        jac = [ca.jacobian(g, a) for a in (yp, y, vs)] + [d_of(g)] + [
            ca.jacobian(T, a) for a in (y, vs)] + [d_of(T)]
        # dense outputs: the blocks are scattered into the sparse Jacobian by position, and a
        # dense DM converts to numpy in one copy (a sparse one element by element)
        self.step_jac = ca.Function("cycle_step_jac", ins + [du],
                                    [g, T] + [ca.densify(j) for j in jac])
        # second derivatives of ℓ_k = c (h_k/T) T_k² − λ_kᵀ g_k in z_k = (yp, y, vs, d), for
        # the exact reduced Hessian, and ∂ℓ_k/∂rate_k for the rate's own curvature in d
        dd = ca.SX.sym("dd", nd)
        lam = ca.SX.sym("lam", 2 * ny)
        cw = ca.SX.sym("c")
        ue = u + ca.mtimes(du, dd)
        ge, Te = equations(ue[0], ue[1], ue[2], p + ca.mtimes(dp_dd, dd))
        z = ca.vertcat(yp, y, vs, dd)
        # h_k/T written as (N h_k/T)/N: on a uniform grid N h_k/T is 1 and ℓ_k is bit for bit
        # c T_k²/N, the form of the uniform grid's figures before the grid could move (the
        # 20-variable solve's path depends on such last-bit differences: measured)
        def hess(n):                          # the blocks for a grid of n steps
            ell = cw * Te ** 2 / n * (n * ue[2] / st.period_s) - ca.dot(lam, ge)
            Hz = ca.substitute(ca.hessian(ell, z)[0], dd, ca.DM.zeros(nd))
            g_rt = ca.substitute(ca.gradient(ell, rt), dd, ca.DM.zeros(nd))
            return ca.Function("cycle_step_hess", ins + [du, lam, cw], [ca.densify(Hz), g_rt])
        self.step_hess = hess(N)
        # compiled once for every grid (compile.native_map, the same bits as CasADi's map:
        # tested). N stays a constant of the Hessian blocks — CasADi folds it (N h/T ... /N
        # cancels), and as an input it changed their last bits, which paths follow — so the
        # C of another grid's blocks tells which of their constants are the grid's
        self._map = native_map(self.step, N)
        self._map_jac = native_map(self.step_jac, N)
        self._map_hess = native_map(self.step_hess, N, variant=lambda: hess(N + 2))
        self._pattern()

    # -- sparsity pattern --------------------------------------------------------------
    def _pattern(self):
        L, ny, N = self.layout, self.layout.ny, self.N
        m = ny - 1
        self.n_eq = 1 + 2 * ny * N + m
        rows, cols = [], []
        blk_r = np.repeat(np.arange(2 * ny), ny)          # row-major dense (2ny × ny) block
        blk_c = np.tile(np.arange(ny), 2 * ny)
        for which in ("yp", "y", "vs"):
            for k in range(1, N + 1):
                r0 = 1 + 2 * ny * (k - 1)
                if which == "yp":
                    c0 = L.y_index(k - 1, 0)
                elif which == "y":
                    c0 = L.y_index(k, 0)
                else:
                    c0 = L.v_index(k, 0)
                rows.append(r0 + blk_r)
                cols.append(c0 + blk_c)
        self._jr = np.concatenate(rows)
        self._jc = np.concatenate(cols)
        # constant rows: x_0 = 0; q_N − q_0 = 0
        cr = [0] + [1 + 2 * ny * N + i for i in range(m)] * 2
        cc = [L.y_index(0, 0)] + [L.y_index(N, 1 + i) for i in range(m)] + [
            L.y_index(0, 1 + i) for i in range(m)]
        cv = [1.0] + [1.0] * m + [-1.0] * m
        self._cr, self._cc, self._cv = np.array(cr), np.array(cc), np.array(cv)
        # the CSC structure of ∂C/∂w, once: each evaluation only permutes its values into it
        rows = np.concatenate([self._cr, self._jr])
        cols = np.concatenate([self._cc, self._jc])
        pattern = sp.csc_matrix((np.arange(1, rows.size + 1, dtype=float), (rows, cols)),
                                shape=(self.n_eq, L.size))
        if pattern.nnz != rows.size:
            raise AssertionError("cycle Jacobian pattern has duplicate entries")
        self._csc_order = pattern.data.astype(np.int64) - 1
        self._csc_indices, self._csc_indptr = pattern.indices, pattern.indptr
        self._hidx = np.array([np.r_[L.y_index(k - 1, 0) + np.arange(ny),
                                     L.y_index(k, 0) + np.arange(ny),
                                     L.v_index(k, 0) + np.arange(ny)] for k in range(1, N + 1)])



class CycleLU:
    """LU factors of ∂C/∂w with its columns permuted (J[:, perm] = L U, SuperLU's pivoting):
    ``solve(b)`` solves J x = b, ``solve(b, trans="T")`` Jᵀ x = b, for b of shape (n,) or
    (n, k), as ``scipy.sparse.linalg.SuperLU.solve`` does for J itself."""

    def __init__(self, lu, perm):
        self.lu, self.perm = lu, perm

    def solve(self, b, trans: str = "N"):
        b = np.asarray(b, float)
        if trans == "N":
            y = self.lu.solve(b)
            x = np.empty_like(y)
            x[self.perm] = y
            return x
        return self.lu.solve(np.ascontiguousarray(b[self.perm]), trans=trans)


class CycleEquations:
    """Periodic-cycle equations of a problem on N steps per cycle, for a design space.

    The compiled functions come from ``cache`` (default :data:`codesign.cache.DEFAULT`), keyed by
    structure; this object adds the numeric part (the design space's fixed parameters)."""

    def __init__(self, problem, space: DesignSpace, N: int, cache=None):
        self.problem, self.space = problem, space
        key = ("cycle", structure_key(problem), int(N), space.S.tobytes(),
               space.to_p_units.tobytes(), (space.hi - space.lo).tobytes())
        fns = (cache or DEFAULT).get(key, lambda: _CycleFunctions(problem, space, int(N)))
        self.__dict__.update(vars(fns))
        self._fns = fns
        # the grid and the stroke on it are this problem's (the cached functions take them as
        # inputs): φ1 = phi0 + stroke_B · d, step lengths h = h0 + steps_B · d
        t, phi = stroke_grid(problem, int(N), 1)
        self.period_s = problem.stroke.period_s
        self.phi0 = space.stroke_fixed(t, phi)
        self.stroke_B = space.stroke_columns(t)              # once: a spline fit costs ~1 ms
        self.h0, self.steps_B = space.steps(problem.stroke, int(N))
        self.stroke_rows = space.stroke_constraints(t, self.h0)   # (A, lb, ub) or None

    def inputs(self, d):
        """The model inputs of scaled design d on this grid (:class:`design.ModelInputs`)."""
        d = np.asarray(d, float)
        return ModelInputs(self.space.p_of(d), self.phi0 + self.stroke_B @ d, self.space.dp_dd,
                           self.stroke_B, self.h0 + self.steps_B @ d, self.steps_B)

    def times(self, d) -> np.ndarray:
        """The grid t_0..t_N [s] of design d (it moves with the power fraction)."""
        return np.r_[0.0, np.cumsum(self.inputs(d).h)]

    def _args(self, w, d, with_du: bool = False):
        """The mapped step function's inputs at (w, d): states, velocities, p per step, the
        stroke u_k = (φ1_k, rate_k, h_k) per step and, for derivatives, du_k/dd per step
        (3, N·nd)."""
        L = self.layout
        Y, Vs = L.Y(w), L.Vs(w)
        u = self.inputs(d)
        P = np.repeat(np.asarray(u.p, float).reshape(-1, 1), self.N, axis=1)
        rates = np.diff(u.phi) / u.h
        args = (Y[:-1].T, Y[1:].T, Vs.T, P, u.phi[1:][None, :], rates[None, :], u.h[None, :])
        if not with_du:
            return args
        drate = (np.diff(u.dphi_dd, axis=0) - rates[:, None] * u.dh_dd) / u.h[:, None]
        du = np.stack([u.dphi_dd[1:], drate, u.dh_dd], axis=1)          # (N, 3, nd)
        return args + (du.transpose(1, 0, 2).reshape(3, -1),)

    def _rate_curvature(self, d):
        """∂²rate_k/∂d² for the power fraction's variable (the only one that moves h): with
        rate = Δφ1_k/h_k and h affine in d, 2 Δφ1_k (∂h_k/∂d_f)²/h_k³ (N,); None otherwise."""
        f = self.space.fraction
        if f < 0:
            return None
        u = self.inputs(d)
        return 2 * np.diff(u.phi) * u.dh_dd[:, f] ** 2 / u.h ** 3

    # -- evaluation --------------------------------------------------------------------
    def residual(self, w, d):
        """C(w, d) (n_eq,) and the torques T_k (N,)."""
        G, T = self._map(*self._args(w, d))
        T = T.ravel()
        L = self.layout
        Y = L.Y(w)
        C = np.concatenate([[Y[0, 0]], G.T.ravel(), Y[-1, 1:] - Y[0, 1:]])
        return C, T

    def jacobian(self, w, d):
        """C, T, sparse ∂C/∂w (csc), ∂C/∂d (dense n_eq × nd), and ∂T_k/∂(w, d) pieces.
        The last evaluation is memoised (Newton's final Jacobian is the adjoint's)."""
        key = (np.asarray(w, float).tobytes(), np.asarray(d, float).tobytes())
        if getattr(self, "_last_key", None) == key:
            return self._last
        self._last_key, self._last = key, self._jacobian(w, d)
        return self._last

    def _jacobian(self, w, d):
        out = self._map_jac(*self._args(w, d, with_du=True))
        G, T, Jyp, Jy, Jvs, Jd_steps, Ty, Tvs, Td = out
        ny, N = self.layout.ny, self.N
        blocks = [B.reshape(2 * ny, N, ny).transpose(1, 0, 2).ravel() for B in (Jyp, Jy, Jvs)]
        # Jyp etc. come as (2ny, N·ny): column block k is step k's dense Jacobian
        data = np.concatenate([self._cv, *blocks])[self._csc_order]
        Jw = sp.csc_matrix((data, self._csc_indices, self._csc_indptr),
                           shape=(self.n_eq, self.layout.size))
        nd = self.space.size
        Jd = np.zeros((self.n_eq, nd))
        Jd[1:1 + 2 * ny * N] = Jd_steps.reshape(2 * ny, N, nd).transpose(1, 0, 2).reshape(
            N * 2 * ny, nd)
        Y = self.layout.Y(w)
        C = np.concatenate([[Y[0, 0]], G.T.ravel(), Y[-1, 1:] - Y[0, 1:]])
        return C, T.ravel(), Jw, Jd, (Ty.reshape(N, ny), Tvs.reshape(N, ny), Td.reshape(N, nd))

    def factor(self, J) -> "CycleLU":
        """LU factors of ∂C/∂w (csc). SuperLU's COLAMD ordering depends on the pattern only,
        which never changes: it is computed at the first factorisation of this structure and
        reused (the columns permuted by a precomputed index map, SuperLU told to keep their
        order). The factors are the same to the last bit (checked) and the ordering's share of
        a factorisation, about a quarter, is saved. Raises RuntimeError if J is singular."""
        fns = self._fns
        if getattr(fns, "_lu_perm", None) is None:
            perm = np.argsort(spla.splu(J).perm_c)
            ids = sp.csc_matrix((np.arange(1, J.nnz + 1, dtype=float), J.indices, J.indptr),
                                shape=J.shape)[:, perm]
            fns._lu_order = ids.data.astype(np.int64) - 1
            fns._lu_indices, fns._lu_indptr, fns._lu_perm = ids.indices, ids.indptr, perm
        Jp = sp.csc_matrix((J.data[fns._lu_order], fns._lu_indices, fns._lu_indptr),
                           shape=J.shape)
        return CycleLU(spla.splu(Jp, permc_spec="NATURAL"), fns._lu_perm)

    def within_bounds(self, w) -> bool:
        """Whether a cycle satisfies the joint NLP's variable bounds."""
        return bool(np.all(np.abs(self.layout.Vs(w)) <= self.vs_bound) and
                    np.all(np.abs(self.layout.Y(w)[:, 1:]) <= self.q_bound))

    @property
    def uniform(self) -> bool:
        """Whether the grid is uniform and fixed (then ⟨T²⟩ is the plain mean over steps)."""
        return not self.steps_B.any() and bool(np.all(self.h0 == self.h0[0]))

    def weights(self, d) -> np.ndarray:
        """h_k / T: ⟨T²⟩ = Σ_k (h_k/T) T_k² (1/N on a uniform grid)."""
        if self.uniform:
            return np.full(self.N, 1.0 / self.N)
        return self.inputs(d).h / self.period_s

    def figures(self, w, T, d):
        """Displacement per cycle [cm] and ⟨T²⟩ [N²·cm²] (step-weighted) of the cycle w, T of
        design d (the grid's step lengths may move with d)."""
        t2 = np.mean(T ** 2) if self.uniform else self.weights(d) @ T ** 2
        return float(self.layout.Y(w)[-1, 0]), float(t2)

    def figure_gradients(self, w, T, Tjac, d):
        """∂(Δx, ⟨T²⟩)/∂w (2 × nw) and ∂/∂d (2 × nd)."""
        L, N, ny = self.layout, self.N, self.layout.ny
        Ty, Tvs, Td = Tjac
        gw = np.zeros((2, L.size))
        gw[0, L.y_index(N, 0)] = 1.0
        c = (2.0 / N) * T if self.uniform else 2.0 * self.weights(d) * T
        gw[1, L.nY - ny * N:L.nY] += (c[:, None] * Ty).ravel()      # states Y_1..Y_N
        gw[1, L.nY:] += (c[:, None] * Tvs).ravel()
        gd = np.zeros((2, self.space.size))
        gd[1] = c @ Td + (T ** 2 / self.period_s) @ self.steps_B
        return gw, gd

    # -- initial guess from the simulator ------------------------------------------------
    def guess_from_trajectory(self, traj):
        """w from the last N steps of a simulated trajectory (shifted so x_0 = 0)."""
        Y = traj.y[-self.N - 1:].copy()
        Y[:, 0] -= Y[0, 0]
        V = traj.v[-self.N:]
        return self.layout.pack(Y, V / self.vscale)

    # -- periodic cycle at a fixed design --------------------------------------------------
    def solve_cycle(self, d, w0, tol: float = 1e-9, max_iter: int = 25, give_up: float = np.inf):
        """Damped Newton on C(w, d) = 0 from w0. Returns (w, ‖C‖_∞, iterations, lu); lu is None
        when the tolerance was not reached (the residual not halved over 4 iterations, or
        max_iter, or above ``give_up`` at w0): the caller falls back to simulation, which is
        cheaper than a stalled Newton."""
        w = np.array(w0, float)
        if np.isfinite(give_up):              # the residual alone first: a far start is only
            r = np.max(np.abs(self.residual(w, d)[0]))      # tested, its Jacobian never needed
            if not r <= give_up:
                return w, r, 0, None
        C, T, J, _, _ = self.jacobian(w, d)
        r = np.max(np.abs(C))
        best = [r]
        for it in range(max_iter):
            if r <= tol:
                return w, r, it, self._factor_or_none(J)
            if len(best) > 4 and r > 0.5 * best[-5]:
                return w, r, it, None              # stagnating: let the caller fall back
            try:
                lu = self.factor(J)
            except RuntimeError:                 # singular Jacobian
                return w, r, it, None
            dw = -lu.solve(C)
            merit = C @ C
            alpha = 1.0
            while alpha >= 1e-4:
                wt = w + alpha * dw
                Ct, _ = self.residual(wt, d)
                if np.all(np.isfinite(Ct)) and Ct @ Ct <= (1 - 1e-4 * alpha) * merit:
                    break
                alpha *= 0.5
            else:
                return w, r, it, None
            w = wt
            C, T, J, _, _ = self.jacobian(w, d)
            r = np.max(np.abs(C))
            best.append(min(r, best[-1]))
        return w, r, max_iter, (self._factor_or_none(J) if r <= tol else None)

    def _factor_or_none(self, J):
        """The factors of a converged cycle's Jacobian, None if it is singular (the cycle is
        then not isolated: no adjoint, no candidate)."""
        try:
            return self.factor(J)
        except RuntimeError:
            return None

    def reduced_hessian(self, d, w, lu, lam, weights=None):
        """Exact Hessians (2, nd, nd) of (Δx, ⟨T²⟩)(d) at a converged cycle: Zᵀ ∇²ℓ_i Z with
        ℓ_i = F_i − λ_iᵀ C and Z = [dw/dd; I] = [−(∂C/∂w)⁻¹ ∂C/∂d; I]. With ``weights`` c (2,)
        the one sum Σ_i c_i ∇²F_i (nd, nd) instead, from one evaluation of the blocks: ℓ is
        linear in (λ, c), so the sum is Zᵀ ∇²(Σ c_i ℓ_i) Z (all IPOPT needs,
        :func:`codesign.nlp.callbacks.lagrangian_hessian`)."""
        L, N, ny, nd = self.layout, self.N, self.layout.ny, self.space.size
        _, _, _, Jd, _ = self.jacobian(w, d)
        Z = np.vstack([-lu.solve(Jd), np.eye(nd)]) if nd else np.zeros((L.size, 0))
        args = self._args(w, d, with_du=True)
        nz = 3 * ny + nd
        # z_k = (Y_{k-1}, Y_k, Vs_k, d): the rows of Z that step k's Hessian block acts on
        Zk = np.concatenate([Z[self._hidx], np.broadcast_to(Z[L.size:], (N, nd, nd))], axis=1)
        curv = self._rate_curvature(d)
        # Δx is linear in w (its ℓ carries c = 0 on ⟨T²⟩); ⟨T²⟩ carries c = 1
        if weights is None:
            combos = [(lam[0], 0.0), (lam[1], 1.0)]
        else:
            c = np.asarray(weights, float)
            combos = [(c[0] * lam[0] + c[1] * lam[1], float(c[1]))]
        out = np.empty((len(combos), nd, nd))
        for i, (lam_i, c_T) in enumerate(combos):
            lam_steps = lam_i[1:1 + 2 * ny * N].reshape(N, 2 * ny).T
            H, g_rt = self._map_hess(*args, lam_steps, c_T)          # (nz, N·nz), (1, N)
            Hk = H.reshape(nz, N, nz).transpose(1, 0, 2)            # step k's dense block
            M = np.einsum("kai,kab,kbj->ij", Zk, Hk, Zk, optimize=True)
            if curv is not None:              # + Σ_k ∂ℓ_k/∂rate_k ∂²rate_k/∂d_f²
                f = self.space.fraction
                M[f, f] += np.asarray(g_rt).ravel() @ curv
            out[i] = 0.5 * (M + M.T)
        return out if weights is None else out[0]

    def reduced(self, d, w, lu):
        """Figures (Δx, ⟨T²⟩), their design gradients (2 × nd) and adjoints (2 × n_eq) at a
        converged cycle w with factorised Jacobian ``lu``: dF/dd = ∂F/∂d − λᵀ ∂C/∂d,
        (∂C/∂w)ᵀ λ = ∂F/∂w."""
        C, T, J, Jd, Tjac = self.jacobian(w, d)
        gw, gd = self.figure_gradients(w, T, Tjac, d)
        lam = np.vstack([lu.solve(gw[i], trans="T") for i in range(2)])
        grad = gd - lam @ Jd
        return np.array(self.figures(w, T, d)), grad, lam
