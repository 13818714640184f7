"""Benchmark: the stroke as decision variables (reference problem, N = 400, one start each).

    python benchmarks/bench_stroke.py [--knots 12]

1. At the fixed design k+ = 700, k− = 100: the paper's triangle (limit cycle, at N = 400 and at
   N = 800), the triangle with the power stroke in 30 % of the period (likewise), the power
   fraction optimised by `solve` from the triangle (max Δx, and min ⟨T²⟩), and the K-knot spline
   stroke optimised by `solve` from the spline through the triangle's knots (its starting
   stroke, also simulated).
2. Co-design of the 8 stiffnesses alone and of the 8 stiffnesses with the K knots, from
   k+ = 700, k− = 100 and the triangle-knot spline: Δx, ⟨T²⟩, verified, iterations, wall time
   (the issue's goal for the joint solve: under 60 s on this machine).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import codesign as cd
from codesign.simulate import limit_cycle

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--knots", type=int, default=12)
    args = ap.parse_args()
    K = args.knots
    base = cd.load_problem(ROOT / "problems" / "reference.yaml",
                           ["design.k_plus=[700,700,700,700]", "design.k_minus=[100,100,100,100]"])
    tri_knots = (180 * (1 - np.abs(1 - 2 * np.arange(K) / K))).tolist()
    spline = base.replace(**{"stroke.shape": "spline", "stroke.knots_deg": tri_knots})
    rows = []
    for label, pr in (("triangle (paper)", base),
                      ("triangle, power_fraction 0.3", base.replace(
                          **{"stroke.power_fraction": 0.3})),
                      (f"spline through the triangle's {K} knots", spline)):
        for N in (400, 800) if "triangle" in label else (400,):
            lc = limit_cycle(pr, steps_per_cycle=N)
            rows.append((label + ("" if N == 400 else ", N = 800"), lc.cycle_displacement_cm,
                         lc.torque_cost_N2cm2, "limit cycle", "", ""))
    for objective in ("max_displacement", "min_torque_cost"):
        t0 = time.perf_counter()
        s = cd.solve(base, cd.SolveOptions(free=("stroke.power_fraction",), multistart=0,
                                           objective=objective))
        rows.append((f"power_fraction optimised ({objective}): "
                     f"{s.design['power_fraction']:.4f}", s.cycle_displacement_cm,
                     s.torque_cost_N2cm2, f"{s.status}, verified {s.verified}",
                     s.iterations["total"], time.perf_counter() - t0))
    t0 = time.perf_counter()
    s = cd.solve(spline, cd.SolveOptions(free=("stroke.knots_deg",), multistart=0))
    rows.append((f"spline, {K} knots optimised", s.cycle_displacement_cm, s.torque_cost_N2cm2,
                 f"{s.status}, verified {s.verified}", s.iterations["total"],
                 time.perf_counter() - t0))
    for free in (("design.k_plus", "design.k_minus"),
                 ("design.k_plus", "design.k_minus", "stroke.knots_deg")):
        t0 = time.perf_counter()
        s = cd.solve(spline, cd.SolveOptions(free=free, multistart=0))
        rows.append((f"co-design of {', '.join(f.split('.')[1] for f in free)}",
                     s.cycle_displacement_cm, s.torque_cost_N2cm2,
                     f"{s.status}, verified {s.verified}", s.iterations["total"],
                     time.perf_counter() - t0))
    print(f"reference problem, N = 400; stiffnesses start at k+ = 700, k- = 100; {K} knots")
    print(f"{'case':<56}{'dx [cm/cycle]':>14}{'<T^2> [N^2cm^2]':>17}  {'status':<34}"
          f"{'iter':>6}{'wall [s]':>10}")
    for r in rows:
        it = f"{r[4]}" if r[4] != "" else ""
        wt = f"{r[5]:.1f}" if r[5] != "" else ""
        print(f"{r[0]:<56}{r[1]:>14.4f}{r[2]:>17.1f}  {r[3]:<34}{it:>6}{wt:>10}")


if __name__ == "__main__":
    main()
