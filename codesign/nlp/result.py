"""Results of a co-design solve: :class:`CycleSolution`, its :class:`Verification`, and the typed
:class:`WarmStart` that carries the solver's internals to a later solve.

``solution.npz`` (written by :meth:`CycleSolution.save`, read by :meth:`WarmStart.load`) holds
only numeric arrays and the names of the design variables, no pickle:

========== =================================================================================
array      meaning
========== =================================================================================
w          the periodic cycle, (vec Y, vec Vs) in :class:`codesign.nlp.cycle.CycleLayout`:
           states Y = (x [cm], q [rad]) at t_0..t_N, scaled velocities Vs at t_1..t_N
d          the design scaled into [0, 1] per variable (value = lo + (hi − lo) d)
lam_g      multipliers of the joint NLP's constraints (cycle rows, running sum, constraint)
lam_x      multipliers of its variable bounds
F0         the figure scales' reference (Δx₀ [cm], ⟨T²⟩₀ [N²·cm²]): a warm solve keeps them
N          steps per cycle of the grid
space_names the design variables, e.g. k_minus[0] … (a warm start must match them)
========== =================================================================================
"""
from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..validate import ProblemError


@dataclass(frozen=True)
class WarmStart:
    """What a later solve needs from an earlier one: the cycle, design and multipliers.

    Pass it as ``solve(problem, options, warm_start=ws)``. It fits a solve with the same design
    variables (``space_names``) on the same grid (``steps_per_cycle``); anything else is refused
    with a message naming both.
    """
    space_names: tuple
    steps_per_cycle: int
    w: np.ndarray = field(repr=False)
    d: np.ndarray = field(repr=False)
    lam_g: np.ndarray = field(repr=False)
    lam_x: np.ndarray = field(repr=False)
    F0: tuple = ()

    def to_npz(self) -> bytes:
        buf = io.BytesIO()
        np.savez(buf, w=self.w, d=self.d, lam_g=self.lam_g, lam_x=self.lam_x,
                 F0=np.asarray(self.F0, float), N=np.array(self.steps_per_cycle),
                 space_names=np.array(self.space_names, dtype=str))
        return buf.getvalue()

    @staticmethod
    def load(path: str | Path) -> "WarmStart":
        """From a ``solution.npz`` or the folder that holds one."""
        path = Path(path)
        if path.is_dir() and not (path / "solution.npz").exists() and (path / "latest").is_dir():
            path = path / "latest"                # a command's folder: its newest run
        if path.is_dir():
            path = path / "solution.npz"
        return WarmStart._read(path, f"--warm-start {path}")

    @staticmethod
    def from_npz(data: bytes) -> "WarmStart":
        """From the bytes :meth:`to_npz` wrote."""
        return WarmStart._read(io.BytesIO(data), "warm start")

    @staticmethod
    def _read(path, what: str) -> "WarmStart":
        try:
            with np.load(path, allow_pickle=False) as z:
                a = {k: z[k] for k in ("w", "d", "lam_g", "lam_x", "F0", "N", "space_names")}
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise ProblemError(f"{what}: not a readable codesign solution "
                               f"({type(exc).__name__}: {exc})") \
                from None
        return WarmStart(tuple(str(s) for s in a["space_names"]), int(a["N"]), a["w"], a["d"],
                         a["lam_g"], a["lam_x"], tuple(map(float, a["F0"])))

    def check_fits(self, names: tuple, N: int, n_w: int) -> None:
        if tuple(self.space_names) != tuple(names) or int(self.steps_per_cycle) != N:
            raise ProblemError(f"warm start: the solution has free variables "
                               f"{list(self.space_names)} on {self.steps_per_cycle} steps/cycle; "
                               f"this solve has {list(names)} on {N}")
        if not all(np.all(np.isfinite(np.asarray(a, float))) for a in
                   (self.w, self.d, self.lam_g, self.lam_x, self.F0)):
            raise ProblemError("warm start: the solution holds non-finite values (NaN or inf); "
                               "accepted: a solution.npz written by a solve")
        if self.w.size != n_w or self.d.size != len(names):
            raise ProblemError(f"warm start: the solution's cycle has {self.w.size} values and "
                               f"{self.d.size} design values; this solve needs {n_w} and "
                               f"{len(names)} (another mechanism?)")


@dataclass(frozen=True)
class Verification:
    """Re-simulation of a design by the forward simulator (see :mod:`codesign.nlp.verify`)."""
    from_nlp_state: dict      # Δx, ⟨T²⟩ of one simulated cycle from the NLP's q_0, rel. diffs
    from_straight: dict       # the same for the limit cycle from the straight start
    verified: bool
    message: str
    at_half_step: dict | None = None   # the straight-start limit cycle at 2N steps per cycle

    def summary(self) -> dict:
        return {"verified": self.verified, "message": self.message,
                "from_nlp_state": self.from_nlp_state, "from_straight": self.from_straight,
                "at_half_step": self.at_half_step}

    @staticmethod
    def from_summary(s: dict | None) -> "Verification | None":
        if s is None:
            return None
        return Verification(s["from_nlp_state"], s["from_straight"], s["verified"], s["message"],
                            s.get("at_half_step"))


@dataclass(frozen=True)
class CycleSolution:
    """Outcome of a co-design solve. ``success`` only when IPOPT reported Solve_Succeeded on the
    joint NLP *and* the design is verified by re-simulation; otherwise ``message`` says why."""
    success: bool
    status: str                   # IPOPT's return status of the joint (simultaneous) NLP
    message: str
    verified: bool
    design: dict                  # free variables (field units)
    design_full: dict             # k_plus, k_minus, theta_low_deg, damping per joint, as used
    cycle_displacement_cm: float
    torque_cost_N2cm2: float
    objective: str
    verification: Verification | None
    iterations: dict              # {"reduced": n, "polish": n, "total": n}
    wall_time_s: float
    steps_per_cycle: int
    history: dict                 # per outer iteration: objective, inf_pr, inf_du
    starts: tuple                 # per start: where from, its design and figures, its optimum
    optima: tuple = ()            # distinct local optima reached: design, Δx, ⟨T²⟩, starts
    screening: tuple = ()         # the multistart's searches on the coarse screening grid
    trajectory: object = field(default=None, repr=False)    # the cycle (simulate.Trajectory)
    warm_start: WarmStart | None = field(default=None, repr=False)
    problem: object = field(default=None, repr=False)
    options: object = field(default=None, repr=False)
    provenance: dict = field(default_factory=dict, repr=False)

    def summary(self) -> dict:
        """The JSON summary, as ``solution.json`` holds it."""
        return {
            "kind": "solve",
            "problem": getattr(self.problem, "name", None),
            "success": self.success, "status": self.status, "message": self.message,
            "verified": self.verified, "objective": self.objective, "design": self.design,
            "design_full": self.design_full, "cycle_displacement_cm": self.cycle_displacement_cm,
            "torque_cost_N2cm2": self.torque_cost_N2cm2,
            "verification": None if self.verification is None else self.verification.summary(),
            "iterations": self.iterations, "wall_time_s": self.wall_time_s,
            "steps_per_cycle": self.steps_per_cycle, "starts": list(self.starts),
            "optima": list(self.optima), "screening": list(self.screening),
            "history": self.history,
            "options": None if self.options is None else self.options.to_dict(),
            "provenance": self.provenance,
        }

    def save(self, out_dir, plot: bool = True, animate: bool = False) -> Path:
        """Write the bundle (problem.yaml, solution.json, solution.npz, cycle.csv, solve.png,
        and with ``animate`` solve.gif: the limb over the optimised cycle)."""
        from .. import results
        return results.save_solution(self, out_dir, plot=plot, animate=animate)
