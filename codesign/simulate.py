"""Forward simulator: implicit (backward) Euler on the quasi-static model, as in the paper.

Each step solves G(v) = 0 (see :mod:`codesign.model.assembly`) for v = ẏ_{n+1} and sets
y_{n+1} = y_n + h v. A step is accepted only when ‖G(v)‖_∞ ≤ ``simulation.newton_tol``
(absolute, in the residual's units N and N·cm).

Two paths evaluate the same CasADi functions (:mod:`codesign.stepper`):

1. Fast path. A block of steps is one compiled CasADi call: a damped Newton method with a
   rate-scaled predictor per step, chained with ``Function.mapaccum``, so no Python runs between
   steps. The block returns each step's final residual norm, which is checked here.
2. Recovery. At the first step of a block that missed the tolerance, the block is cut; that step
   is re-solved by damped Newton with Armijo backtracking from several initial guesses, and if
   that fails by halving the step (recursively, up to ``simulation.max_subdivisions`` times).
   The fast path then resumes. Such steps are counted and listed (``recovered_steps``).
   A step that cannot be recovered stops the run: the result has ``success=False`` and says at
   which step and time, and with what residual.

Figures of merit (docs/MODEL.md): net displacement over the run, displacement of every cycle
(x at cycle ends), third-cycle displacement, torque cost ⟨T²⟩ = Σ h_n T_n² / Σ h_n over the steps
(the rectangle rule consistent with backward Euler; the mean over steps on a uniform grid)
[N²·cm²], and, on request, the change of the figures when the step is halved. The grid is the
stroke's (:mod:`codesign.model.stroke`): uniform, or for a triangle with f ≠ ½ two step lengths
with the reversal on a grid point; a compiled block never spans a change of step length.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import interrupt, resources
from .cache import DEFAULT
from .model import build_model, params_from_problem, stroke_grid, structure_key
from .model.stroke import cycle_steps, stroke_function, time_mean
from .problem import Problem
from .stepper import Stepper

BLOCK = 200  # steps per compiled call


@dataclass(frozen=True)
class Trajectory:
    """Sampled motion on the time grid (K+1 points).

    t [s]; x [cm] body position; q (K+1, m) passive joint angles [rad]; phi1 [rad] link-1 angle;
    torque [N·cm] actuator torque (torque[0] is NaN: it is defined by the step that ends at t_k).
    """
    t: np.ndarray
    x: np.ndarray
    q: np.ndarray
    phi1: np.ndarray
    torque: np.ndarray
    v: np.ndarray  # (K+1, 1+m) velocities ẏ [cm/s, rad/s] (row 0: NaN)

    @property
    def y(self) -> np.ndarray:
        return np.column_stack([self.x, self.q])


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of a forward simulation. Figures are over the completed steps only; when
    ``success`` is False they are NaN and ``message`` says where and why the run stopped."""
    success: bool
    status: str
    message: str
    cycles: int
    steps_per_cycle: int
    net_displacement_cm: float
    cycle_displacement_cm: tuple
    third_cycle_displacement_cm: float
    torque_cost_N2cm2: float
    recovered_steps: tuple          # step indices (1-based: the step ending at t_k) that needed recovery
    unrecovered_steps: int
    max_residual: float             # largest accepted ‖G‖_∞ [N or N·cm]
    wall_time_s: float
    trajectory: Trajectory
    halving: dict | None = None     # step-halving convergence figures, when asked
    failed_step: int | None = None
    problem: Problem | None = field(default=None, repr=False)
    provenance: dict = field(default_factory=dict, repr=False)

    @property
    def last_cycle_torque_cost_N2cm2(self) -> float:
        """⟨T²⟩ over the last simulated cycle alone [N²·cm²] — when the motion has settled, the
        limit cycle's figure that ``solve`` and ``pareto`` report. ``torque_cost_N2cm2`` is the
        mean over every simulated step, the start-up from the straight limb included."""
        if not self.success:
            return math.nan
        N = self.steps_per_cycle
        return time_mean(self.trajectory.torque[-N:] ** 2, self.trajectory.t[-N - 1:])

    def summary(self) -> dict:
        """The JSON summary (no trajectory), as ``summary.json`` holds it."""
        out = {
            "kind": "simulate", "problem": getattr(self.problem, "name", None),
            "success": self.success, "status": self.status, "message": self.message,
            "cycles": self.cycles, "steps_per_cycle": self.steps_per_cycle,
            "net_displacement_cm": self.net_displacement_cm,
            "cycle_displacement_cm": list(self.cycle_displacement_cm),
            "third_cycle_displacement_cm": self.third_cycle_displacement_cm,
            "torque_cost_N2cm2": self.torque_cost_N2cm2,
            "torque_cost_over": "all simulated cycles, the start-up included",
            "last_cycle_torque_cost_N2cm2": self.last_cycle_torque_cost_N2cm2,
            "recovered_steps": len(self.recovered_steps),
            "recovered_step_indices": list(self.recovered_steps),
            "unrecovered_steps": self.unrecovered_steps,
            "failed_step": self.failed_step,
            "max_residual": self.max_residual,
            "wall_time_s": self.wall_time_s,
        }
        if self.halving is not None:
            out["step_halving"] = self.halving
        out["provenance"] = self.provenance
        return out

    def save(self, out_dir, plot: bool = True, animate: bool = False):
        """Write the bundle (problem.yaml, summary.json, trajectory.csv, simulate.png, and with
        ``animate`` simulate.gif: the limb over the last cycles)."""
        from . import results
        return results.save_simulation(self, out_dir, plot=plot, animate=animate)


def stepper(problem: Problem, cache=None) -> Stepper:
    """The step machinery of ``problem``'s structure and tolerance, built once per ``cache``
    (default :data:`codesign.cache.DEFAULT`): building the rootfinder costs ~0.1 s."""
    s = problem.simulation
    key = ("stepper", structure_key(problem), s.newton_tol, s.max_newton_iter)
    return (cache or DEFAULT).get(key, lambda: Stepper(build_model(problem), s.newton_tol,
                                                        s.max_newton_iter, block=BLOCK))


def speed_limits(problem) -> np.ndarray:
    """(ny,) speeds no physical step exceeds: |ẋ| ≤ 20 ω L and |q̇| ≤ 100 ω, with ω the stroke's
    rate limit [rad/s] (every stroke turns slower) and L the limb's length. The resistive laws
    saturate in speed, so a quasi-static step where link 1 barely turns (a spline's dwell) is
    nearly scale-free, and Newton can land on a spurious root with |ẋ| ~ 1e155 cm/s that meets
    the residual tolerance; measured physical speeds stay below 3 ω L and 5 ω."""
    w = np.deg2rad(problem.stroke.rate_limit_deg_s)
    L = problem.mechanism.links * problem.mechanism.link_length_cm
    return np.r_[20 * w * L, np.full(problem.mechanism.links - 1, 100 * w)]


def _march(stp: Stepper, sim, t, phi, hs, p, y0, stroke, vmax=None) -> dict:
    """Implicit-Euler steps over the grid (t, φ1) with step lengths hs (K,): compiled blocks of
    one step length, each step's residual checked, recovery at the first that misses the
    tolerance (module docstring)."""
    K, ny = len(t) - 1, stp.model.ny
    Y = np.full((K + 1, ny), np.nan)
    V = np.full((K + 1, ny), np.nan)
    TQ = np.full(K + 1, np.nan)
    Y[0] = y0
    rates = np.diff(phi) / hs
    change = np.r_[np.flatnonzero(hs[1:] != hs[:-1]) + 1, K]     # where the step length changes
    v_last, rate_last = np.zeros(ny), rates[0]
    recovered: list[int] = []
    max_res = 0.0
    k = 0                                     # steps done
    B = stp.block
    failed, r_fast = None, math.nan
    while k < K:
        interrupt.check()
        i0 = np.minimum(np.arange(k, k + B), K - 1)   # past the end: repeat the last step (ignored)
        h = hs[k]
        ys, vs, res, tq = stp.fast_block(Y[k], v_last, rate_last,
                                         np.vstack([phi[i0], phi[i0 + 1]]), h, p)
        lim = min(B, K - k, int(change[np.searchsorted(change, k, side="right")]) - k)
        good = (res[:lim] <= sim.newton_tol) & np.all(np.isfinite(ys[:lim]), axis=1)
        if vmax is not None:                  # a spurious root far beyond physical speeds
            good &= np.all(np.abs(vs[:lim]) <= vmax, axis=1)
        n_ok = lim if good.all() else int(np.argmin(good))
        if n_ok:
            Y[k + 1:k + 1 + n_ok], V[k + 1:k + 1 + n_ok] = ys[:n_ok], vs[:n_ok]
            TQ[k + 1:k + 1 + n_ok] = tq[:n_ok]
            max_res = max(max_res, float(res[:n_ok].max()))
            k += n_ok
            v_last, rate_last = V[k].copy(), rates[k - 1]
        if n_ok == lim:
            continue
        # step k+1 missed the tolerance on the fast path: recover it
        r_fast = float(res[n_ok])
        out = stp.robust_step(Y[k], v_last * (rates[k] / rate_last), t[k], hs[k], p, stroke,
                              max_depth=sim.max_subdivisions, vmax=vmax)
        if out is None:
            failed = k + 1
            break
        y1, v1, T1, r1, _how = out
        k += 1
        Y[k], V[k], TQ[k] = y1, v1, T1
        v_last, rate_last = v1.copy(), rates[k - 1]
        max_res = max(max_res, r1)
        recovered.append(k)
    return dict(Y=Y, V=V, TQ=TQ, recovered=recovered, max_res=max_res, failed=failed,
                r_fast=r_fast)


def simulate(problem: Problem, *, steps_per_cycle: int | None = None, cycles: int | None = None,
             y0=None, halving: bool = False, p=None, cache=None) -> SimulationResult:
    """Simulate ``problem`` from the straight start (or from ``y0`` = (x, q)).

    steps_per_cycle, cycles default to the problem's ``simulation`` section. ``halving=True`` runs
    again with twice the steps per cycle and reports the relative change of the figures.
    ``p`` overrides the parameter vector (see :class:`codesign.model.ParamLayout`).
    cache : where the compiled step functions live (default :data:`codesign.cache.DEFAULT`).
    """
    from .results import provenance
    t_start = time.perf_counter()
    _check_proximal(problem)
    sim = problem.simulation
    N = steps_per_cycle or sim.steps_per_cycle
    C = cycles or sim.cycles
    if N % 2 or N < 4:
        raise ValueError(f"steps_per_cycle: must be an even integer >= 4, got {N}")
    resources.check_simulation(problem, steps_per_cycle=N, cycles=C, written=False)
    if N != sim.steps_per_cycle:              # the grid only (the rest stays as given)
        problem = dataclasses.replace(problem, simulation=dataclasses.replace(
            sim, steps_per_cycle=N))
    stp = stepper(problem, cache)
    ny = stp.model.ny
    p = params_from_problem(problem) if p is None else np.asarray(p, float)
    t, phi = stroke_grid(problem, N, C)
    K = len(t) - 1
    hs = np.tile(cycle_steps(problem.stroke, N), C)
    stroke = stroke_function(problem.stroke)      # φ1(t) between grid points (substeps)

    m = _march(stp, sim, t, phi, hs, p, np.zeros(ny) if y0 is None else np.asarray(y0, float),
               stroke, speed_limits(problem))
    Y, V, TQ, recovered, max_res, failed, r_fast = (m[k] for k in (
        "Y", "V", "TQ", "recovered", "max_res", "failed", "r_fast"))
    wall = time.perf_counter() - t_start
    traj = Trajectory(t=t, x=Y[:, 0], q=Y[:, 1:], phi1=phi, torque=TQ, v=V)
    if failed is not None:
        msg = (f"step {failed} (t = {t[failed]:.6f} s, cycle {(failed - 1) // N + 1}) did not "
               f"converge: fast-path residual {r_fast:.3e}, no recovery (damped Newton from 3 "
               f"guesses, {sim.max_subdivisions} subdivisions) reached newton_tol "
               f"{sim.newton_tol:g}")
        nan = math.nan
        return SimulationResult(False, "step_failed", msg, C, N, nan, tuple(), nan, nan,
                                tuple(recovered), 1, max_res, wall, traj, failed_step=failed,
                                problem=problem, provenance=provenance())
    xs = Y[::N, 0]
    cyc = tuple(float(d) for d in np.diff(xs))
    msg = (f"{K} steps converged (max residual {max_res:.1e}); "
           f"{len(recovered)} needed recovery")
    result = SimulationResult(
        True, "ok", msg, C, N, float(Y[-1, 0] - Y[0, 0]), cyc,
        cyc[2] if len(cyc) >= 3 else math.nan, time_mean(TQ[1:] ** 2, t),
        tuple(recovered), 0, max_res, wall, traj, problem=problem, provenance=provenance())
    if halving:
        fine = simulate(problem, steps_per_cycle=2 * N, cycles=C, y0=y0, p=p, cache=cache)
        result = _with_halving(result, fine)
    return result


def _check_proximal(problem) -> None:
    """The simulator and the cycle NLP move passive joints; a limb with every joint driven has
    none (its motions are chosen by :mod:`codesign.actuated`)."""
    if problem.mechanism.actuation != "proximal":
        from .validate import ProblemError
        raise ProblemError("mechanism.actuation: all drives every joint, so there is no passive "
                           "motion to simulate or co-design; its motions are optimised by "
                           "codesign.actuated (the fully actuated family of codesign fronts); "
                           "simulate, solve, pareto and sweep take actuation: proximal")


HALVING_TOL = 0.02   # a larger change of the figures under step halving is warned about


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def _with_halving(coarse: SimulationResult, fine: SimulationResult) -> SimulationResult:
    import dataclasses
    if not fine.success:
        info = {"success": False, "message": f"halved-step run failed: {fine.message}"}
    else:
        info = {
            "success": True,
            "steps_per_cycle_fine": fine.steps_per_cycle,
            "net_displacement_cm_fine": fine.net_displacement_cm,
            "torque_cost_N2cm2_fine": fine.torque_cost_N2cm2,
            "rel_change_net_displacement": _rel(coarse.net_displacement_cm,
                                                fine.net_displacement_cm),
            "rel_change_torque_cost": _rel(coarse.torque_cost_N2cm2, fine.torque_cost_N2cm2),
            "tolerance": HALVING_TOL,
        }
        worst = max(info["rel_change_net_displacement"], info["rel_change_torque_cost"])
        if worst > HALVING_TOL:
            info["warning"] = (f"halving the step changes the figures by {worst:.1%} (more than "
                               f"{HALVING_TOL:.0%}): {coarse.steps_per_cycle} steps per cycle "
                               f"is too coarse for these figures")
    return dataclasses.replace(coarse, halving=info)


@dataclass(frozen=True)
class LimitCycle:
    """The periodic motion reached by repeated simulation.

    converged: the cycle-start state repeated to ``tol`` (‖Δq‖_∞ [rad] and the change of the
    displacement per cycle [cm]); cycles: how many were simulated; last: the final cycle.
    """
    converged: bool
    cycles: int
    cycle_displacement_cm: float
    torque_cost_N2cm2: float
    last: SimulationResult
    message: str


def limit_cycle(problem: Problem, *, steps_per_cycle: int | None = None, y0=None, p=None,
                max_cycles: int = 300, tol: float = 1e-7, chunk: int = 5) -> LimitCycle:
    """Simulate cycle after cycle (from the straight start, or y0) until the cycle repeats.

    The figures are those of the last simulated cycle; ``last`` is the last chunk of cycles
    (its trajectory ends with that cycle)."""
    if max_cycles < 1:
        raise ValueError(f"max_cycles: must be >= 1, got {max_cycles}")
    N = steps_per_cycle or problem.simulation.steps_per_cycle
    y = np.zeros(problem.mechanism.links) if y0 is None else np.asarray(y0, float).copy()
    done = 0
    while done < max_cycles:
        c = min(chunk, max_cycles - done)
        res = simulate(problem, steps_per_cycle=N, cycles=c, y0=np.r_[0.0, y[1:]], p=p)
        if not res.success:
            return LimitCycle(False, done, math.nan, math.nan, res,
                              f"simulation failed after {done} cycles: {res.message}")
        done += c
        tr = res.trajectory
        qs = tr.q[::N]                         # cycle-start states of this chunk
        ds = np.asarray(res.cycle_displacement_cm)
        dq = np.max(np.abs(qs[-1] - qs[-2]))
        dd = abs(ds[-1] - ds[-2]) if len(ds) > 1 else math.inf
        y = tr.y[-1]
        if dq <= tol and dd <= tol:
            break
    converged = dq <= tol and dd <= tol
    t2_last = res.last_cycle_torque_cost_N2cm2
    msg = (f"cycle repeated after {done} cycles (Δq {dq:.1e} rad, Δ(Δx) {dd:.1e} cm)"
           if converged else f"cycle did not repeat to {tol:g} within {max_cycles} cycles "
                             f"(last Δq {dq:.1e} rad, Δ(Δx) {dd:.1e} cm)")
    return LimitCycle(converged, done, float(ds[-1]), t2_last, res, msg)
