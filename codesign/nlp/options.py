"""Solver settings of the cycle co-design, apart from the physics: a frozen :class:`SolveOptions`.

The problem file's ``codesign:`` section maps onto it field by field (:func:`load_options`); in
Python it is built directly and changed with :meth:`SolveOptions.replace` — a Pareto sweep changes
the objective and the budget here, never the :class:`codesign.problem.Problem`.
"""
from __future__ import annotations

import functools

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..problem import SOLVER_SECTION, read_problem_file, split_overrides
from ..validate import ProblemError, build, choice, fmt, integer, number
from . import objectives
from .design import FREE_FIELDS


DEFAULT_MULTISTART = 24
"""Measured (benchmarks/bench_multistart.py, 8 free stiffnesses, N = 400, seed 0): 2 of 20 seeded
single starts reached the best known optimum (6.028 cm/cycle), 12 stopped at 5.107 (the same
2 of 20 in the two rounds before). With p = 0.10 a multistart of 1 + 24 starts misses the best
with probability 0.9^25 = 0.07 (one start: 0.90; the 5 % level would take 29). On the screen's
200 steps 4 of 44 starts reached its basin (p = 0.09, a miss probability of 0.10 for 24),
on 400 steps 2 of 44 (docs/CODESIGN.md). Directly: the default solve with the multistart seeds
0, 1, 2 and 3 found the best known optimum every time (41.9–88.9 s on 2 cores)."""

DEFAULT_SCREEN_STEPS = 200
"""Steps per cycle of the multistart's screening searches: the further starts' local searches
run on this coarser grid, and the ``screen_keep`` best distinct optima they reach are refined on
the solve's own grid (:func:`codesign.solve`). Measured (benchmarks/bench_global.py, 8 free
stiffnesses, N = 400, one run): 38.8 s against 53.2 s with every start on 400 steps; screened
6.028 cm/cycle (the screen's best, 5.908 on 200 steps, reached by 3 of its 24 starts, refines
to it), unscreened 5.926 (none of the same 24 starts reached the best basin on 400 steps). On
100 steps the screen's best refines to 5.926 only: not coarser."""


@dataclass(frozen=True)
class SolveOptions:
    """How :func:`codesign.solve` co-designs a problem (every field validated on construction).

    free : design fields the NLP chooses (:data:`codesign.nlp.design.FREE_FIELDS`); a scalar field
        of the problem frees one uniform value, a list field one value per joint.
    bounds : {field: (lo, hi)} in the field's unit; default the paper's [0, 700] N·cm/rad for
        stiffness, [−90, 0] deg for θ_low, [0, 1] N·cm·s/rad for damping.
    objective : a registered objective (:data:`codesign.nlp.objectives.OBJECTIVES`).
        ``max_displacement`` with ``torque_budget_N2cm2`` set means
        ``max_displacement_within_budget``; ``min_torque_cost`` with ``min_displacement_cm`` set
        means ``min_torque_cost_for_displacement``.
    torque_budget_N2cm2 : ⟨T²⟩ ≤ this [N²·cm²], for the budget form.
    min_displacement_cm : Δx ≥ this [cm], for the displacement form.
    steps_per_cycle : the NLP's time grid (even).
    multistart : extra seeded starting designs (Latin hypercube; default
        :data:`DEFAULT_MULTISTART`, chosen from a measurement: docs/CODESIGN.md); seed : their
        seed. They run on local processes (all cores) unless an executor is given.
    screen_steps_per_cycle : the grid on which the multistart's starts are searched first
        (default :data:`DEFAULT_SCREEN_STEPS`); the ``screen_keep`` best distinct optima found
        there are then solved from on ``steps_per_cycle``. None, or a grid not coarser than
        ``steps_per_cycle``, searches every start on ``steps_per_cycle`` itself.
    verify_rel_tol : re-simulation agreement required for ``verified`` (relative; Δx relative to
        max(|Δx|, verify_floor_cm) [cm], since a relative test of a zero displacement is void).
    halving_rel_tol : the largest change of Δx and ⟨T²⟩ when the design is re-simulated with
        half the time step, for ``verified`` (default 0.02: the reference's optimum changes by
        0.83 % at 400 steps per cycle, 1.56 % at 200, 2.9 % at 100); None skips the check.
    ipopt : extra IPOPT options, passed through to both IPOPT stages.
    """
    free: tuple = ()
    bounds: Mapping[str, Any] = field(default_factory=dict)
    objective: str = "max_displacement"
    torque_budget_N2cm2: float | None = None
    min_displacement_cm: float | None = None
    steps_per_cycle: int = 400
    multistart: int = DEFAULT_MULTISTART
    seed: int = 0
    screen_steps_per_cycle: int | None = DEFAULT_SCREEN_STEPS
    screen_keep: int = 3
    verify_rel_tol: float = 0.01
    verify_floor_cm: float = 0.01
    halving_rel_tol: float | None = 0.02
    ipopt: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "free", _free(self.free))
        object.__setattr__(self, "bounds", _bounds(self.bounds))
        self._check_objective()
        integer("codesign.steps_per_cycle", self.steps_per_cycle, lo=4, hi=100000, even=True)
        integer("codesign.multistart", self.multistart, lo=0, hi=1000)
        integer("codesign.seed", self.seed, lo=0)
        if self.screen_steps_per_cycle is not None:
            integer("codesign.screen_steps_per_cycle", self.screen_steps_per_cycle, lo=4,
                    hi=100000, even=True)
        integer("codesign.screen_keep", self.screen_keep, lo=1, hi=1000)
        number("codesign.verify_rel_tol", self.verify_rel_tol, lo=0, hi=1, lo_open=True)
        number("codesign.verify_floor_cm", self.verify_floor_cm, lo=0, hi=1, unit="cm")
        if self.halving_rel_tol is not None:
            number("codesign.halving_rel_tol", self.halving_rel_tol, lo=0, hi=1, lo_open=True)
        if not isinstance(self.ipopt, Mapping) or not all(isinstance(k, str) for k in self.ipopt):
            raise ProblemError(f"codesign.ipopt: must be a mapping of IPOPT option names to "
                               f"values, got {fmt(self.ipopt)}")
        object.__setattr__(self, "ipopt", dict(self.ipopt))
        if self.ipopt:
            _check_ipopt(self.ipopt)

    def _check_objective(self):
        choice("codesign.objective", self.objective, tuple(objectives.OBJECTIVES))
        if self.torque_budget_N2cm2 is not None:
            number("codesign.torque_budget_N2cm2", self.torque_budget_N2cm2, lo=0, lo_open=True,
                   unit="N²·cm²")
        if self.min_displacement_cm is not None:
            number("codesign.min_displacement_cm", self.min_displacement_cm, unit="cm")
        implied = {("max_displacement", "torque_budget_N2cm2"): "max_displacement_within_budget",
                   ("min_torque_cost", "min_displacement_cm"): "min_torque_cost_for_displacement"}
        for (name, opt), target in implied.items():
            if self.objective == name and getattr(self, opt) is not None:
                object.__setattr__(self, "objective", target)
        need = objectives.OBJECTIVES[self.objective].bound_option
        for opt in ("torque_budget_N2cm2", "min_displacement_cm"):
            if opt == need and getattr(self, opt) is None:
                raise ProblemError(f"codesign.{opt}: required by objective {self.objective}, "
                                   f"got nothing")
            if opt != need and getattr(self, opt) is not None:
                users = [o.name for o in objectives.OBJECTIVES.values() if o.bound_option == opt]
                raise ProblemError(f"codesign.{opt}: goes with objective {' or '.join(users)}, "
                                   f"got it with {self.objective}")

    # -- access ----------------------------------------------------------------------------
    @property
    def objective_entry(self) -> objectives.Objective:
        return objectives.OBJECTIVES[self.objective]

    @property
    def bound_value(self) -> float | None:
        """The constraint's right-hand side in figure units (None when unconstrained)."""
        opt = self.objective_entry.bound_option
        return None if opt is None else getattr(self, opt)

    def replace(self, **changes) -> "SolveOptions":
        """A re-validated copy. Changing ``objective`` drops a constraint value it does not use."""
        if "objective" in changes:
            entry = objectives.get(changes["objective"]) if changes["objective"] in \
                objectives.OBJECTIVES else None
            keep = entry.bound_option if entry else None
            for opt in ("torque_budget_N2cm2", "min_displacement_cm"):
                if opt != keep and opt not in changes:
                    changes[opt] = None
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["free"] = list(self.free)
        d["bounds"] = {k: list(v) for k, v in self.bounds.items()}
        return d

    @staticmethod
    def from_dict(raw: Mapping) -> "SolveOptions":
        """From a problem file's ``codesign:`` mapping (unknown keys are errors)."""
        raw = dict(raw or {})
        if "free" in raw and isinstance(raw["free"], str):
            raw["free"] = [raw["free"]]
        return build(SolveOptions, raw, SOLVER_SECTION)


def load_options(path: str | Path, overrides=None) -> SolveOptions:
    """The ``codesign:`` section of a problem file, with its ``codesign.*`` overrides applied."""
    _, solver = split_overrides(overrides)
    raw = read_problem_file(path, solver)
    return SolveOptions.from_dict(raw.get(SOLVER_SECTION) or {})


def _free(free) -> tuple:
    if isinstance(free, str):
        free = (free,)
    if not isinstance(free, (list, tuple)):
        raise ProblemError(f"codesign.free: must be a list of fields from "
                           f"{', '.join(FREE_FIELDS)}, got {fmt(free)}")
    for i, f in enumerate(free):
        choice(f"codesign.free[{i}]", f, tuple(FREE_FIELDS))
    if len(set(free)) != len(free):
        raise ProblemError(f"codesign.free: lists a field twice, got {list(free)}")
    return tuple(free)


def _bounds(given) -> dict:
    if not isinstance(given, Mapping):
        raise ProblemError(f"codesign.bounds: must be a mapping field -> [lo, hi], "
                           f"got {fmt(given)}")
    bounds = {k: f.default_bounds for k, f in FREE_FIELDS.items()}
    for key, b in given.items():
        path = f"codesign.bounds.{key}"
        choice(path, key, tuple(FREE_FIELDS))
        if not isinstance(b, (list, tuple)) or len(b) != 2:
            raise ProblemError(f"{path}: must be [lo, hi], got {fmt(b)}")
        lo, hi = FREE_FIELDS[key].default_bounds
        unit = FREE_FIELDS[key].unit
        blo = number(f"{path}[0]", b[0], lo=lo, hi=hi, unit=unit)
        bhi = number(f"{path}[1]", b[1], lo=blo, hi=hi, unit=unit)
        if bhi <= blo:
            raise ProblemError(f"{path}: must have lo < hi, got {list(b)}")
        bounds[key] = (blo, bhi)
    return bounds


@functools.lru_cache(maxsize=64)
def _ipopt_error(items: tuple) -> str | None:
    """IPOPT's own complaint about these options (None: accepted): a one-variable NLP is built
    with them, so unknown names and wrong value types are found before any solve starts."""
    import casadi as ca
    x = ca.SX.sym("x")
    try:
        ca.nlpsol("check", "ipopt", {"x": x, "f": x * x},
                  {"ipopt": {"print_level": 0, "sb": "yes", **dict(items)}, "print_time": False})
    except RuntimeError as exc:
        return str(exc).strip().splitlines()[-1].split(": ", 1)[-1]
    return None


def _check_ipopt(opts: dict) -> None:
    try:
        err = _ipopt_error(tuple(sorted(opts.items())))
    except TypeError:                           # an unhashable value (a list, a mapping)
        err = "values must be numbers or strings"
    if err:
        raise ProblemError(f"codesign.ipopt: {err}; accepted: IPOPT's options "
                           f"(https://coin-or.github.io/Ipopt/OPTIONS.html), got {fmt(opts)}")
