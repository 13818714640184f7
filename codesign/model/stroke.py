"""The prescribed stroke of joint 1: link 1's absolute angle φ1 over one period T.

Two shapes (``stroke.shape``), each a function of the phase s = frac(t/T) ∈ [0, 1):

``triangle`` (the paper's): 0 → A over the power stroke, the first share f of the period
(``power_fraction``, default ½), then back to 0 over the recovery stroke, at constant speeds A/(fT)
and A/((1 − f)T)::

    φ1(s) = A s / f            for s ≤ f,
    φ1(s) = A (1 − s)/(1 − f)  for s > f,

which for f = ½ is A (1 − |1 − 2s|), at constant speed 2A/T. The reference has A = π rad,
T = 60/52 s (docs/MODEL.md).

``spline``: the periodic cubic spline (C², periodic in value, slope and curvature) through K ≥ 4
knots φ1(j/K) = knots_deg[j], j = 0..K−1, at equally spaced phases (SciPy's ``CubicSpline`` with
``bc_type="periodic"``). It is linear in the knots: on a grid of phases, φ1 = B · knots with a
fixed (n, K) matrix B (:func:`spline_basis`), which is how the co-design NLP moves the stroke.

Grids: ``stroke_grid`` evaluates the stroke at t_k = k T/N from the integer phase (k mod N)/N, so
that with N even the triangle's reversal falls on a grid point and its rates are exact.
"""
from __future__ import annotations

import numpy as np


def _triangle(phase, A: float, f: float):
    phase = np.asarray(phase, float)
    if f == 0.5:                      # the paper's stroke, exactly as the first version had it
        return A * (1.0 - np.abs(1.0 - 2.0 * phase))
    return np.where(phase <= f, A * phase / f, A * (1.0 - phase) / (1.0 - f))


def spline_basis(K: int, phase) -> np.ndarray:
    """(len(phase), K): φ1(phase) = B @ knots for the periodic cubic spline through K knots at
    phases j/K (each column: the spline through one unit knot)."""
    from scipy.interpolate import CubicSpline
    x = np.arange(K + 1) / K
    Y = np.vstack([np.eye(K), np.eye(K)[:1]])           # knot K repeats knot 0 (periodic)
    return CubicSpline(x, Y, bc_type="periodic")(np.mod(np.asarray(phase, float), 1.0))


def stroke_at_phase(stroke, phase) -> np.ndarray:
    """φ1 [rad] of a :class:`codesign.problem.Stroke` at phases in [0, 1)."""
    if stroke.shape == "triangle":
        return _triangle(phase, np.deg2rad(stroke.amplitude_deg), stroke.power_fraction)
    knots = np.deg2rad(np.asarray(stroke.knots_deg, float))
    return spline_basis(len(knots), phase) @ knots


def stroke_function(stroke):
    """t [s] ↦ φ1(t) [rad] (for the simulator's substeps between grid points)."""
    T = stroke.period_s

    def phi(t):
        return float(stroke_at_phase(stroke, np.mod(np.asarray(t, float) / T, 1.0)))
    return phi


def stroke_grid(problem, steps_per_cycle: int, cycles: int):
    """Times [s] and stroke angles [rad] on the uniform grid t_k = k T/N, k = 0..cycles·N.

    With N even the triangle's reversals (f = ½) fall on grid points, so (φ1_{k+1} − φ1_k)/h is
    exactly ±2A/T. Each cycle repeats the first exactly.
    """
    T = problem.stroke.period_s
    k = np.arange(cycles * steps_per_cycle + 1)
    t = k * (T / steps_per_cycle)
    one = stroke_at_phase(problem.stroke, np.arange(steps_per_cycle) / steps_per_cycle)
    return t, np.append(np.tile(one, cycles), one[0])     # evaluated from the integer phase
