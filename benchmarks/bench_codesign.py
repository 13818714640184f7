"""Benchmark: the 8-variable joint-wise co-design (k+ and k− per passive joint), one start,
cold and warm, and against the first version's evaluation path in the same run.

    python benchmarks/bench_codesign.py [--drag 2] [--no-baseline]

1. Cold: one start (multistart 0) from the uniform design k+ = 700, k− = 100 N·cm/rad.
2. Warm: the same co-design after a small change of the problem (body drag 0 → 2 N), started
   from the cold solution (design, cycle, multipliers; IPOPT warm-start options).
3. Baseline: step 1 again in a subprocess with CODESIGN_NATIVE=0 (compiled functions called
   through CasADi with DM conversions, as the first version did).
Prints IPOPT iterations (feasible-path + joint NLP), wall times, the designs, and the ratios.
The CasADi functions are compiled and cached on disk first, so compile time is not counted;
each timed solve is the second in its process (the IPOPT solvers are built by the first).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from codesign import SolveOptions, WarmStart, load_problem, solve

ROOT = Path(__file__).resolve().parents[1]


def show(tag, sol):
    print(f"{tag}: {sol.status}, verified={sol.verified}, iterations {sol.iterations}, "
          f"wall {sol.wall_time_s:.1f} s")
    print(f"    Δx/cycle {sol.cycle_displacement_cm:.5f} cm, ⟨T²⟩ {sol.torque_cost_N2cm2:.6g} N²·cm²")
    print("    k+ [N·cm/rad]:", np.round(sol.design_full["k_plus"], 2).tolist())
    print("    k− [N·cm/rad]:", np.round(sol.design_full["k_minus"], 2).tolist())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--drag", type=float, default=2.0, help="body drag of the warm run [N]")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--cold-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    base = load_problem(ROOT / "problems" / "reference.yaml", [
        "design.k_plus=[700,700,700,700]", "design.k_minus=[100,100,100,100]"])
    opts = SolveOptions(free=("design.k_plus", "design.k_minus"), multistart=0)
    t0 = time.perf_counter()
    solve(base, opts)                                  # build + compile, not timed
    print(f"warm-up (model build, compile, solver builds): {time.perf_counter() - t0:.1f} s")
    cold = solve(base, opts)
    show("cold, F_b = 0 N", cold)
    if args.cold_only:
        print(f"COLD_WALL {cold.wall_time_s:.4f}")
        return
    if not args.no_baseline:
        env = {**os.environ, "CODESIGN_NATIVE": "0"}
        out = subprocess.run([sys.executable, __file__, "--cold-only"], env=env,
                             capture_output=True, text=True).stdout
        t_base = float(out.split("COLD_WALL")[-1])
        print(f"baseline (CODESIGN_NATIVE=0, DM conversions): {t_base:.2f} s; "
              f"now {cold.wall_time_s:.2f} s: {t_base / cold.wall_time_s:.2f}x faster")
    tmp = ROOT / "results" / "bench_codesign"
    cold.save(tmp, plot=False)
    changed = base.replace(**{"body.drag_N": args.drag})
    warm = solve(changed, opts, warm_start=WarmStart.load(tmp))
    show(f"warm, F_b = {args.drag:g} N", warm)
    ref = solve(changed, opts)
    show(f"cold, F_b = {args.drag:g} N (for comparison)", ref)
    print(f"warm / cold iterations (same problem, F_b = {args.drag:g} N): "
          f"{warm.iterations['total']} / {ref.iterations['total']} = "
          f"{warm.iterations['total'] / max(ref.iterations['total'], 1):.2f}")
    print(f"warm / cold wall time: {warm.wall_time_s:.1f} / {ref.wall_time_s:.1f} s = "
          f"{warm.wall_time_s / ref.wall_time_s:.2f}")


if __name__ == "__main__":
    main()
