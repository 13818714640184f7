"""Verification of a co-designed cycle by the forward simulator.

The returned design is re-simulated (a) from the NLP's periodic state for one cycle, (b) from
the straight start until the cycle repeats (:func:`codesign.simulate.limit_cycle`), and (c) as
(b) with half the time step (twice the steps per cycle). It is ``verified`` only if Δx and ⟨T²⟩
of (a) and (b) agree with the NLP's within ``verify_rel_tol``, those of (c) within
``halving_rel_tol``, and (b)'s torque stays within ``stroke.max_torque_Ncm`` when one is set:
re-simulating on the NLP's own grid cannot see a time step that is too coarse (20 steps per
cycle reported 2.911 cm/cycle where 4000 give 4.004), (c) bounds that error. The displacement's differences are relative to max(|Δx|, ``verify_floor_cm``) (a
relative test of a zero displacement, e.g. of symmetric springs, is meaningless without a
floor). A design can have more than one periodic cycle: when (a) agrees and (b) does not, the
NLP's cycle is a periodic motion of the design but not the one reached from rest, and the
message says so (on the 8-variable front, ⟨T²⟩ ≤ 1 391 N²·cm²: the NLP's cycle gives 1.6267
cm/cycle, the straight start settles on −0.2328); (c) is then read against (b), whose cycle it
re-simulates, so that another orbit is not reported as a time-step error. The message then also
gives the NLP's cycle's largest Floquet multiplier (:func:`floquet_max_abs`): below 1 it is a
second attracting cycle (0.691 at that point), above 1 a cycle the appendage cannot stay on.
Measured halving changes of the uniform optimum (k− = 92.48): 0.83 % at 400 steps per
cycle, 1.56 % at 200, 2.9 % at 100, 16 % at 20.
"""
from __future__ import annotations

import numpy as np

from ..simulate import limit_cycle, simulate
from .result import Verification


def _rel(a, b, floor=1e-12):
    return abs(a - b) / max(abs(b), floor)


def _agreement(res_ok: bool, dx_sim, t2_sim, dx, T2, floor) -> dict:
    if not res_ok:
        return {}
    return {"cycle_displacement_cm": dx_sim, "torque_cost_N2cm2": t2_sim,
            "rel_diff_displacement": _rel(dx_sim, dx, floor),
            "rel_diff_torque_cost": _rel(t2_sim, T2)}


def verify(problem, eq, w, d, dx, T2, rel_tol: float, floor_cm: float,
           halving_tol: float | None = None) -> Verification:
    """Re-simulate design d (a) from the NLP's q_0 for one cycle, (b) from the straight start,
    (c) from the straight start with half the step (skipped when halving_tol is None)."""
    p = eq.space.p_of(d)
    q0 = eq.layout.Y(w)[0]
    one = simulate(problem, steps_per_cycle=eq.N, cycles=1, y0=np.r_[0.0, q0[1:]], p=p)
    a = {"success": one.success, "message": one.message, **_agreement(
        one.success, one.cycle_displacement_cm[0] if one.success else None,
        one.torque_cost_N2cm2, dx, T2, floor_cm)}
    lc = limit_cycle(problem, steps_per_cycle=eq.N, p=p, max_cycles=300, tol=1e-7)
    b = {"success": lc.last.success, "converged": lc.converged, "cycles": lc.cycles,
         "message": lc.message, **_agreement(lc.last.success, lc.cycle_displacement_cm,
                                             lc.torque_cost_N2cm2, dx, T2, floor_cm)}
    ok_a = one.success and a["rel_diff_displacement"] <= rel_tol and \
        a["rel_diff_torque_cost"] <= rel_tol
    ok_b = lc.last.success and b["rel_diff_displacement"] <= rel_tol and \
        b["rel_diff_torque_cost"] <= rel_tol
    c, ok_c = _halved(problem, eq, p, dx, T2, floor_cm, halving_tol)
    if ok_a and not ok_b and lc.last.success:     # another cycle from rest: is the NLP's stable?
        a["max_abs_floquet_multiplier"] = floquet_max_abs(problem, eq.N, p, np.r_[0.0, q0[1:]])
    t_max, t_peak = problem.stroke.max_torque_Ncm, None
    if t_max is not None and lc.last.success:         # the motor's limit on the re-simulation
        t_peak = float(np.max(np.abs(lc.last.trajectory.torque[-eq.N:])))
    ok_t = t_peak is None or t_peak <= t_max * (1 + 1e-6)
    b["max_abs_torque_Ncm"] = t_peak
    if ok_a and ok_b and ok_c and ok_t:
        msg = (f"re-simulation agrees: from the NLP state Δx {a['rel_diff_displacement']:.1e}, "
               f"⟨T²⟩ {a['rel_diff_torque_cost']:.1e}; from the straight start "
               f"Δx {b['rel_diff_displacement']:.1e}, ⟨T²⟩ {b['rel_diff_torque_cost']:.1e} "
               f"(relative, tolerance {rel_tol:g})" + (
                   f"; at half the step Δx {c['rel_diff_displacement']:.1e}, ⟨T²⟩ "
                   f"{c['rel_diff_torque_cost']:.1e} (tolerance {halving_tol:g})" if c else ""))
        return Verification(a, b, True, msg, c)
    parts = _failure_parts(a, b, c, (ok_a, ok_b, ok_c), dx, T2, halving_tol, floor_cm)
    if not ok_t:
        parts.append(f"the torque reaches {t_peak:.6g} N·cm on the re-simulated cycle, above "
                     f"stroke.max_torque_Ncm {t_max:g}")
    return Verification(a, b, False, "NOT verified — " + "; ".join(parts), c)


def _failure_parts(a, b, c, oks, dx, T2, halving_tol, floor_cm) -> list:
    """What failed, one clause per check. When the NLP's cycle repeats from its own state (a)
    but the straight start settles elsewhere (b), the design has more than one periodic cycle
    and the NLP's is not the one reached from rest; (c) is then read against (b), the cycle the
    half step re-simulates, so that a different orbit is not reported as a time-step error."""
    ok_a, ok_b, ok_c = oks
    parts = []
    if not ok_a:
        parts.append("from the NLP state: " + (
            f"Δx differs by {a['rel_diff_displacement']:.2%}, ⟨T²⟩ by "
            f"{a['rel_diff_torque_cost']:.2%}" if a["success"] else a["message"]))
    other_orbit = ok_a and not ok_b and b["success"]
    if not ok_b:
        parts.append("from the straight start: " + (
            f"Δx {b['cycle_displacement_cm']:.4f} cm vs NLP {dx:.4f} cm "
            f"({b['rel_diff_displacement']:.2%}), ⟨T²⟩ {b['rel_diff_torque_cost']:.2%}; "
            f"{b['message']}" if b["success"] else b["message"]) + (
            " — the NLP's cycle repeats from its own state, so this design has another "
            "periodic cycle, and the NLP's is not the one reached from rest" + _stability(a)
            if other_orbit else ""))
    if not ok_c:
        head = f"at half the time step ({c['steps_per_cycle']} steps/cycle): "
        if not c.get("success"):
            parts.append(head + c["message"])
        elif other_orbit:            # the half step re-simulates (b)'s cycle: compare with it
            r = _agreement(True, c["cycle_displacement_cm"], c["torque_cost_N2cm2"],
                           b["cycle_displacement_cm"], b["torque_cost_N2cm2"],
                           max(floor_cm, 1e-12))
            rd, rt = r["rel_diff_displacement"], r["rel_diff_torque_cost"]
            parts.append(head + (
                f"the straight start's cycle has Δx {c['cycle_displacement_cm']:.4f} cm against "
                f"{b['cycle_displacement_cm']:.4f} cm at the full step ({rd:.2%}), ⟨T²⟩ "
                f"{rt:.2%}, tolerance {halving_tol:.0%}: " + (
                    "the time step is too coarse for it too" if max(rd, rt) > halving_tol else
                    "the step is not the cause")))
        else:
            parts.append(head + (
                f"Δx {c['cycle_displacement_cm']:.4f} cm vs {dx:.4f} cm on the NLP's grid "
                f"({c['rel_diff_displacement']:.2%}), ⟨T²⟩ {c['torque_cost_N2cm2']:.6g} vs "
                f"{T2:.6g} N²·cm² ({c['rel_diff_torque_cost']:.2%}), tolerance "
                f"{halving_tol:.0%}: the time step is too coarse"))
    return parts


def _stability(a: dict) -> str:
    if "max_abs_floquet_multiplier" not in a:
        return ""
    mu = a["max_abs_floquet_multiplier"]
    if mu is None:
        return (" (its stability is not known: a re-simulation from a perturbed state of the "
                "NLP's cycle failed)")
    return (f" (the NLP's cycle is stable, largest Floquet multiplier {mu:.3g}: a second "
            f"attracting cycle, reached from other initial states)" if mu < 1 else
            f" (the NLP's cycle is unstable, largest Floquet multiplier {mu:.3g}: the "
            f"appendage cannot stay on it)")


def floquet_max_abs(problem, N: int, p, y0, h: float = 1e-6) -> float | None:
    """The largest |Floquet multiplier| of the periodic cycle through state y0 = (x, q): the
    spectral radius of the one-cycle map's Jacobian ∂q_N/∂q_0 (x is cyclic and left out), by
    central differences of one simulated cycle per perturbed joint angle (2 × joints cycles).
    Below 1 the cycle attracts its neighbourhood; None if a simulation fails. The multipliers
    are insensitive to h here: 0.69133 and 0.01982 at 1e-4, 1e-5 and 1e-6 rad (the cycle at
    ⟨T²⟩ ≤ 1 391 N²·cm² of the 8-variable front)."""
    y0 = np.asarray(y0, float)
    n = len(y0) - 1
    M = np.empty((n, n))
    for j in range(n):
        ends = []
        for sign in (1.0, -1.0):
            y = y0.copy()
            y[j + 1] += sign * h
            r = simulate(problem, steps_per_cycle=N, cycles=1, y0=y, p=p)
            if not r.success:
                return None
            ends.append(r.trajectory.y[-1][1:])
        M[:, j] = (ends[0] - ends[1]) / (2 * h)
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _halved(problem, eq, p, dx, T2, floor_cm, tol):
    """(c): the straight-start limit cycle at 2N steps per cycle against the NLP's figures."""
    if tol is None:
        return None, True
    lc = limit_cycle(problem, steps_per_cycle=2 * eq.N, p=p, max_cycles=300, tol=1e-7)
    c = {"success": lc.last.success, "converged": lc.converged, "steps_per_cycle": 2 * eq.N,
         "message": lc.message, **_agreement(lc.last.success, lc.cycle_displacement_cm,
                                             lc.torque_cost_N2cm2, dx, T2, floor_cm)}
    ok = lc.last.success and c["rel_diff_displacement"] <= tol and \
        c["rel_diff_torque_cost"] <= tol
    return c, ok
