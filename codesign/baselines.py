"""The paper's baseline, an evolutionary search over the joint stiffnesses, and the
multi-objective one a user would pick instead (NSGA-II, through pymoo).

The paper ran MATLAB's genetic algorithm: population min(max(10·nvars, 40), 100), 200
generations, fitness = displacement in the third cycle from the straight start, bounds
[0, 700] N·cm/rad, other settings default. We use SciPy's ``differential_evolution`` with the same
population size (SciPy's ``popsize`` is per variable: ⌈P / nvars⌉), the same number of
generations, the same fitness and bounds, Latin-hypercube initialisation, no gradient polish
(the GA has none) and tol = 0 so that every generation runs, as the paper's did. DE is not MATLAB's
GA (its mutation and crossover differ), but it is the standard evolutionary optimiser of the
allowed dependencies and at least as strong on smooth box-bounded problems; the budget of
fitness evaluations — the cost that matters here — is the same: P × (generations + 1).

Every evaluation is one forward simulation (3 cycles), run in parallel over the cores
(``workers``), seeded. The history records the best fitness after each generation.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import differential_evolution

from .nlp.design import DesignSpace
from .problem import Problem


def paper_population(nvars: int) -> int:
    return min(max(10 * nvars, 40), 100)


class _ThirdCycle:
    """Picklable fitness of scaled design d from its third cycle from the straight start:
    ``figures=False``: −Δx [cm] (1e3 for a failed simulation, a very bad design); ``True``:
    (−Δx [cm], ⟨T²⟩ [N²·cm²]) ((1e3, 1e9) for a failed one).

    No admissibility filter: a joint cannot fold past ``mechanism.fold_limit_deg`` because the
    model's fold contact stops it, in this simulator as in the cycle NLP — both optimise the
    same physics over the same bounds."""

    def __init__(self, problem: Problem, free, figures: bool = False):
        from .nlp import SolveOptions
        self.problem, self.options = problem, SolveOptions(free=tuple(free))
        self.figures = figures
        self._space = None

    def __call__(self, d):
        from .simulate import simulate
        if self._space is None:
            self._space = DesignSpace.from_problem(self.problem, self.options)
        res = simulate(self.problem, cycles=3, p=self._space.p_of(np.asarray(d)))
        if not res.success:
            return (1e3, 1e9) if self.figures else 1e3
        dx = -res.cycle_displacement_cm[2]
        if not self.figures:
            return dx
        return (dx, res.last_cycle_torque_cost_N2cm2)


@dataclass(frozen=True)
class BaselineResult:
    design: dict                # best design, field units
    d: np.ndarray               # scaled
    third_cycle_displacement_cm: float
    nfev: int
    generations: int
    population: int
    wall_time_s: float
    history: tuple              # (generation, best third-cycle displacement [cm], wall time [s])
    message: str
    failed_evaluations: int


def evolutionary_baseline(problem: Problem, free, *, generations: int = 200,
                          population: int | None = None, seed: int = 0,
                          workers: int | None = None, executor=None,
                          progress=None) -> BaselineResult:
    """Differential evolution with the paper's GA budget over the design fields ``free``
    (within their default bounds). Fitness evaluations run on ``executor`` (its ``map``; default
    local processes, ``workers`` of them)."""
    from .executor import local_executor
    from .nlp import SolveOptions
    free = tuple(free)
    space = DesignSpace.from_problem(problem, SolveOptions(free=free))
    nd = space.size
    P = population or paper_population(nd)
    popsize = math.ceil(P / nd)
    fit = _ThirdCycle(problem, free)
    hist = []
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)

    def callback(intermediate_result):
        g = len(hist) + 1
        hist.append((g, -float(intermediate_result.fun), time.perf_counter() - t0))
        if g % 10 == 0 or g == generations:
            say(f"generation {g}/{generations}: best third-cycle Δx "
                f"{-intermediate_result.fun:.4f} cm ({time.perf_counter() - t0:.0f} s)")

    with local_executor(executor, workers) as ex:
        res = differential_evolution(fit, [(0.0, 1.0)] * nd, maxiter=generations,
                                     popsize=popsize, init="latinhypercube", tol=0.0, atol=0.0,
                                     seed=seed, polish=False, updating="deferred",
                                     workers=ex.map, callback=callback)
    wall = time.perf_counter() - t0
    return BaselineResult(space.as_dict(res.x), np.asarray(res.x), -float(res.fun),
                          int(res.nfev), len(hist), popsize * nd, wall, tuple(hist),
                          str(res.message), 0)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FrontBaselineResult:
    """NSGA-II's final non-dominated set: designs (field units and scaled), third-cycle figures."""
    designs: tuple              # per point: {name: value}
    d: np.ndarray               # (n, nd) scaled
    third_cycle_displacement_cm: np.ndarray
    third_cycle_torque_cost_N2cm2: np.ndarray
    nfev: int
    generations: int
    population: int
    seed: int
    wall_time_s: float


def nsga2_baseline(problem: Problem, free, *, generations: int = 200,
                   population: int | None = None, seed: int = 0, workers: int | None = None,
                   executor=None, progress=None) -> FrontBaselineResult:
    """pymoo's NSGA-II over the design fields ``free`` (default bounds, scaled to [0, 1]) with
    the paper's budget (population ``paper_population``, 200 generations), fitness (Δx, ⟨T²⟩)
    of the third cycle; seeded; evaluations on ``executor`` (default local processes).
    Needs the ``[baselines]`` extra (pymoo)."""
    try:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.callback import Callback
        from pymoo.core.problem import Problem as PymooProblem
        from pymoo.optimize import minimize
    except ImportError:
        from .validate import ProblemError
        raise ProblemError("baseline --method nsga2: needs pymoo; install with "
                           "pip install -e '.[baselines]'") from None
    from .executor import local_executor
    from .nlp import SolveOptions
    free = tuple(free)
    space = DesignSpace.from_problem(problem, SolveOptions(free=free))
    P = population or paper_population(space.size)
    fit = _ThirdCycle(problem, free, figures=True)
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()

    class _Report(Callback):
        def notify(self, algorithm):
            g = algorithm.n_gen
            if g % 10 == 0 or g == generations:
                say(f"generation {g}/{generations}: {len(algorithm.opt)} non-dominated "
                    f"({time.perf_counter() - t0:.0f} s)")

    with local_executor(executor, workers) as ex:
        class _Pm(PymooProblem):
            def __init__(self):
                super().__init__(n_var=space.size, n_obj=2, xl=0.0, xu=1.0)

            def _evaluate(self, X, out, *args, **kwargs):
                out["F"] = np.array(list(ex.map(fit, list(X))), float)

        res = minimize(_Pm(), NSGA2(pop_size=P), ("n_gen", generations), seed=seed,
                       callback=_Report(), verbose=False)
    X = np.atleast_2d(res.X)
    F = np.atleast_2d(res.F)
    order = np.argsort(F[:, 1])
    X, F = X[order], F[order]
    return FrontBaselineResult(tuple(space.as_dict(x) for x in X), X, -F[:, 0], F[:, 1],
                               int(res.algorithm.evaluator.n_eval), generations, P, seed,
                               time.perf_counter() - t0)


def hypervolume(dx, t2, ref_dx: float = 0.0, ref_t2: float = 20000.0) -> float:
    """Area dominated by the points (Δx [cm], ⟨T²⟩ [N²·cm²]) — maximise Δx, minimise ⟨T²⟩ —
    and bounded by the reference point (ref_dx, ref_t2) [cm·N²·cm²]."""
    pts = sorted((float(t), float(x)) for x, t in zip(dx, t2)
                 if np.isfinite(x) and np.isfinite(t) and x > ref_dx and t < ref_t2)
    area, best = 0.0, ref_dx
    for i, (t, x) in enumerate(pts):
        best = max(best, x)
        t_next = pts[i + 1][0] if i + 1 < len(pts) else ref_t2
        area += (best - ref_dx) * (t_next - t)
    return area
