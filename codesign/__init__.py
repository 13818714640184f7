"""codesign: co-design of compliant appendages swimming through resistive media.

Pipeline: Problem (YAML) → Model (CasADi functions) → Simulator | CycleNLP → Result → files.

The public API (docs/API.md)::

    import codesign as cd
    problem = cd.load_problem("problems/reference.yaml")
    sim = cd.simulate(problem)                                  # SimulationResult
    sol = cd.solve(problem, cd.SolveOptions(free=("design.k_minus",)))   # CycleSolution
    front = cd.pareto_front(problem, cd.SolveOptions(free=("design.k_minus",)), points=5)
    again = cd.load_result("results/reference/solve")           # any bundle, back as a result
"""
__version__ = "0.2.0"

from .cache import Cache
from .executor import SerialExecutor
from .nlp import OBJECTIVES, CycleSolution, SolveOptions, WarmStart, load_options, solve
from .pareto import ParetoFront, pareto_front
from .problem import Problem, ProblemError, load_problem
from .results import load_result
from .simulate import SimulationResult, Trajectory, limit_cycle, simulate

__all__ = ["Cache", "CycleSolution", "OBJECTIVES", "ParetoFront", "Problem", "ProblemError",
           "SerialExecutor", "SimulationResult", "SolveOptions", "Trajectory", "WarmStart",
           "limit_cycle", "load_options", "load_problem", "load_result", "pareto_front",
           "simulate", "solve", "__version__"]
