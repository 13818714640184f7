"""Periodic-cycle co-design NLP: design space, cycle transcription, solve and verification."""
from .design import DesignSpace
from .cycle import CycleEquations, CycleLayout
from .optimize import CycleSolution, solve, verify, warm_start_of

__all__ = ["DesignSpace", "CycleEquations", "CycleLayout", "CycleSolution", "solve", "verify", "warm_start_of"]
