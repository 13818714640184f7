"""Periodic-cycle co-design NLP: options, objectives, design space, cycle transcription, the
feasible-path and joint IPOPT stages, verification, results (one module each)."""
from .cycle import CycleEquations, CycleLayout
from .design import FREE_FIELDS, DesignSpace
from .objectives import OBJECTIVES, Objective
from .options import SolveOptions, load_options
from .result import CycleSolution, Verification, WarmStart
from .solver import solve
from .verify import verify

__all__ = ["CycleEquations", "CycleLayout", "CycleSolution", "DesignSpace", "FREE_FIELDS",
           "OBJECTIVES", "Objective", "SolveOptions", "Verification", "WarmStart", "load_options",
           "solve", "verify"]
