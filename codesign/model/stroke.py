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

Grids. The spline and the paper's triangle (f = ½) are sampled on the uniform grid
t_k = k T/N from the integer phase (k mod N)/N, so that with N even the triangle's reversal falls
on a grid point and its rates are exact. A triangle with f ≠ ½ is sampled on the grid whose
reversal is a grid point as well: N/2 steps of h₁ = f T/(N/2) on the power stroke and N/2 of
h₂ = (1 − f) T/(N/2) on the recovery, so φ1_k = A k/(N/2) rises (and falls) by the same angle
each step and every rate is exact. On the uniform grid the reversal falls between grid points
for most f, the grid's swept angle falls short of A by up to A/(N f), and the figures zigzag by
~1 % with a period of 2/N in f (measured at N = 400 around f = 0.35: Δx 3.928…3.963 cm/cycle),
which a gradient-based optimiser over f would chase; on this grid the figures are smooth in f
(the step lengths are affine in f and the angles do not move), and the power fraction is a
co-design variable like any other (:mod:`codesign.nlp.design`). Time averages on a grid are
step-weighted: ⟨T²⟩ = Σ_k h_k T_k² / Σ_k h_k (:func:`time_mean`), the mean over steps on the
uniform grid.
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


def stroke_rate(stroke) -> float:
    """ω = 2 × swing / T [rad/s], the scale of the stroke's speeds: the paper's triangle's rate
    (swing = amplitude_deg), or for a spline the rate that sweeps its range twice a period."""
    swing = stroke.amplitude_deg if stroke.shape == "triangle" else \
        stroke.range_deg[1] - stroke.range_deg[0]
    return 2 * np.deg2rad(swing) / stroke.period_s


def warped(stroke) -> bool:
    """Whether the stroke is sampled on the reversal-aligned grid (a triangle with f ≠ ½)."""
    return stroke.shape == "triangle" and stroke.power_fraction != 0.5


def triangle_steps(f: float, T: float, N: int) -> np.ndarray:
    """The reversal-aligned grid's step lengths [s]: N/2 of f T/(N/2), then the rest of
    (1 − f) T/(N − N/2) (module docstring)."""
    n1 = N // 2
    return np.r_[np.full(n1, f * T / n1), np.full(N - n1, (1.0 - f) * T / (N - n1))]


def cycle_steps(stroke, steps_per_cycle: int) -> np.ndarray:
    """The step lengths h_k [s] of one cycle, k = 1..N (module docstring)."""
    N, T = steps_per_cycle, stroke.period_s
    if not warped(stroke):
        return np.full(N, T / N)
    return triangle_steps(stroke.power_fraction, T, N)


def cycle_grid(stroke, steps_per_cycle: int):
    """Times t_0..t_N [s] and φ1 [rad] of one cycle on the stroke's grid (module docstring)."""
    N, T = steps_per_cycle, stroke.period_s
    if not warped(stroke):
        t = np.arange(N + 1) * (T / N)
        one = stroke_at_phase(stroke, np.arange(N) / N)
        return t, np.append(one, one[0])
    n1, A = N // 2, np.deg2rad(stroke.amplitude_deg)
    k = np.arange(N + 1)
    t = np.r_[0.0, np.cumsum(cycle_steps(stroke, N))]
    t[n1], t[N] = stroke.power_fraction * T, T          # the reversal and the period, exactly
    phi = np.where(k <= n1, A * k / n1, A * (N - k) / (N - n1))
    return t, phi


def stroke_grid(problem, steps_per_cycle: int, cycles: int):
    """Times [s] and stroke angles [rad] on the stroke's grid over ``cycles`` cycles,
    k = 0..cycles·N (module docstring). Each cycle repeats the first exactly."""
    T, N = problem.stroke.period_s, steps_per_cycle
    t1, phi1 = cycle_grid(problem.stroke, N)
    if not warped(problem.stroke):
        k = np.arange(cycles * N + 1)
        return k * (T / N), np.append(np.tile(phi1[:-1], cycles), phi1[0])
    t = np.concatenate([c * T + t1[:-1] for c in range(cycles)] + [[cycles * T]])
    return t, np.append(np.tile(phi1[:-1], cycles), phi1[0])


def time_mean(values, t) -> float:
    """The time average of per-step values (step k ends at t_k) over the grid t: Σ h_k v_k / Σ h_k,
    the plain mean on a uniform grid."""
    values = np.asarray(values, float)
    h = np.diff(np.asarray(t, float))
    if np.allclose(h, h[0], rtol=1e-12, atol=0.0):
        return float(np.mean(values))
    return float(h @ values / h.sum())
