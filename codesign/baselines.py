"""The paper's baseline: an evolutionary search over the joint stiffnesses.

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


class _Fitness:
    """Picklable fitness: −(third-cycle displacement) [cm] of the design with scaled d.

    No admissibility filter: a joint cannot fold past ``mechanism.fold_limit_deg`` because the
    model's fold contact stops it, in this simulator as in the cycle NLP — both optimise the
    same physics over the same bounds."""

    def __init__(self, problem: Problem, free):
        from .nlp import SolveOptions
        self.options = SolveOptions(free=tuple(free))
        self.problem, self.free = problem, tuple(free)
        self._space = None

    def __call__(self, d):
        from .simulate import simulate
        if self._space is None:
            self._space = DesignSpace.from_problem(self.problem, self.options)
        res = simulate(self.problem, cycles=3, p=self._space.p_of(np.asarray(d)))
        if not res.success:
            return 1e3                      # a failed simulation is a very bad design
        return -res.cycle_displacement_cm[2]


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
    fit = _Fitness(problem, free)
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
