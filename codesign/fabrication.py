"""From stiffness to printable joints: the paper's calibration and four-point-bending conversion.

Four-point bending (paper Eq. 2): a joint between two rigid links loaded by F at distance a from
the supports, with measured deflection d, turns by θ = 2 arctan(a/d) away from straight, so with
the constant inner moment M = F a / 2

    k = F a / (2 (π − 2 arctan(a/d)))          [N·cm/rad for F in N, a in cm]

Calibration (paper Sec. IV-A): joints printed 4.7, 3.0, 1.5 mm thick measured 48.5, 24.3,
10.9 N·cm/rad. The paper fits stiffness linearly in thickness (R² = 0.93 on its full data);
we fit the same straight line to these three published points by least squares and invert it.
Outside the calibrated thicknesses (1.5–4.7 mm) the line is an extrapolation, flagged as such.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CALIBRATION_MM = np.array([4.7, 3.0, 1.5])
CALIBRATION_NCM = np.array([48.5, 24.3, 10.9])


def four_point_bending_stiffness(F_N, a_cm, d_cm):
    """Rotational stiffness [N·cm/rad] from force F [N], lever a [cm], deflection d [cm] (> 0)."""
    F, a, d = (np.asarray(v, float) for v in (F_N, a_cm, d_cm))
    if np.any(a <= 0) or np.any(d <= 0):
        raise ValueError(f"four_point_bending_stiffness: a and d must be > 0 cm, got a={a_cm}, "
                         f"d={d_cm}")
    return F * a / (2 * (np.pi - 2 * np.arctan(a / d)))


@dataclass(frozen=True)
class LinearFit:
    slope: float          # N·cm/rad per mm
    intercept: float      # N·cm/rad
    r2: float

    def stiffness(self, thickness_mm):
        return self.intercept + self.slope * np.asarray(thickness_mm, float)

    def thickness(self, k):
        """Joint thickness [mm] for stiffness k [N·cm/rad]."""
        return (np.asarray(k, float) - self.intercept) / self.slope


def calibration_fit(t_mm=CALIBRATION_MM, k=CALIBRATION_NCM) -> LinearFit:
    t_mm, k = np.asarray(t_mm, float), np.asarray(k, float)
    A = np.column_stack([t_mm, np.ones_like(t_mm)])
    (slope, intercept), *_ = np.linalg.lstsq(A, k, rcond=None)
    pred = A @ [slope, intercept]
    r2 = 1 - np.sum((k - pred) ** 2) / np.sum((k - k.mean()) ** 2)
    return LinearFit(float(slope), float(intercept), float(r2))


def thickness_table(design_full: dict, fit: LinearFit | None = None) -> list[dict]:
    """Joint thickness per passive joint for k− (the compliant direction; k+ is realised by a
    physical stop in the paper's prototypes). Rows flag extrapolation outside 1.5–4.7 mm."""
    fit = fit or calibration_fit()
    rows = []
    lo, hi = CALIBRATION_MM.min(), CALIBRATION_MM.max()
    for j, (kp, km) in enumerate(zip(design_full["k_plus"], design_full["k_minus"])):
        t = float(fit.thickness(km))
        note = "ok" if lo <= t <= hi else ("below the thinnest calibrated joint" if t < lo
                                           else "above the thickest calibrated joint")
        if t <= 0:
            note = "not printable (fit gives ≤ 0 mm)"
        rows.append({"joint": j + 2, "k_plus_Ncm_rad": float(kp), "k_minus_Ncm_rad": float(km),
                     "thickness_mm": t, "note": note})
    return rows
