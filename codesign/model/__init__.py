"""Symbolic model: kinematics, media force laws, springs, and their assembly (CasADi SX)."""
from .assembly import Model, ParamLayout, build_model, params_from_problem
from .stroke import stroke_angle, stroke_grid

__all__ = ["Model", "ParamLayout", "build_model", "params_from_problem", "stroke_angle",
           "stroke_grid"]
