"""Solution files: ``solution.npz`` (primal/dual arrays, for warm starts) beside ``solution.json``.

No pickle: the NPZ holds only numeric arrays and an array of variable names (loaded with
``allow_pickle=False``).
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..problem import ProblemError


def solution_npz(sol) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, w=sol.w, d=sol.d, lam_g=sol.lam_g, lam_x=sol.lam_x,
             F0=np.asarray(sol.F0, float), N=np.array(sol.steps_per_cycle),
             space_names=np.array(sol.space_names, dtype=str))
    return buf.getvalue()


def load_solution(path: str | Path) -> dict:
    """Load a ``solution.npz`` (or the folder holding one) for a warm start."""
    path = Path(path)
    if path.is_dir():
        path = path / "solution.npz"
    try:
        with np.load(path, allow_pickle=False) as z:
            out = {k: z[k] for k in ("w", "d", "lam_g", "lam_x", "F0", "N", "space_names")}
    except (OSError, KeyError, ValueError) as exc:
        raise ProblemError(f"--warm-start {path}: not a readable codesign solution ({exc})") \
            from None
    out["space_names"] = [str(s) for s in out["space_names"]]
    return out
