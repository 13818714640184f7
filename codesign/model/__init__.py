"""Symbolic model: kinematics, media force laws, springs, and their assembly (CasADi SX)."""
from .assembly import Model, ParamLayout, build_model, params_from_problem, structure_key
from .stroke import stroke_at_phase, stroke_grid

__all__ = ["Model", "ParamLayout", "build_model", "params_from_problem", "structure_key",
           "stroke_at_phase", "stroke_grid"]
