"""The prescribed stroke of joint 1: a triangle wave of link 1's absolute angle.

    φ1(t) = A · (1 − |1 − 2 frac(t/T)|)

rises 0 → A over the power stroke (first half period) and falls back over the recovery stroke, at
constant angular speed 2A/T. The reference has A = π rad, T = 60/52 s (docs/MODEL.md).
"""
from __future__ import annotations

import numpy as np


def stroke_angle(t, period: float, amplitude: float):
    """φ1(t) [rad] for times t [s] (array-like)."""
    frac = np.mod(np.asarray(t, dtype=float) / period, 1.0)
    return amplitude * (1.0 - np.abs(1.0 - 2.0 * frac))


def stroke_grid(problem, steps_per_cycle: int, cycles: int):
    """Times [s] and stroke angles [rad] on the uniform grid t_k = k T/N, k = 0..cycles·N.

    With N even the reversals fall on grid points, so (φ1_{k+1} − φ1_k)/h is exactly ±2A/T.
    """
    T = problem.stroke.period_s
    A = np.deg2rad(problem.stroke.amplitude_deg)
    k = np.arange(cycles * steps_per_cycle + 1)
    t = k * (T / steps_per_cycle)
    # evaluate from the integer phase so reversal points are exact
    phase = np.mod(k, steps_per_cycle) / steps_per_cycle
    return t, A * (1.0 - np.abs(1.0 - 2.0 * phase))
