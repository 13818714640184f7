"""Benchmark: the default global search, screened and unscreened, in one run (8 stiffnesses).

    python benchmarks/bench_global.py

Solves the 8-variable co-design (k+ and k− per passive joint, reference problem, N = 400, from
k+ = 700, k− = 100) with the default options — 1 + 24 seeded starts, the 24 searched first on
the 200-step screening grid and the best 3 distinct optima refined on 400 — and then with
``screen_steps_per_cycle=None`` (every start searched on 400 steps, the default before), each on
local processes (all cores). Prints each one's wall time, answer, status, iterations and winning
start, and the wall-time ratio.
"""
from __future__ import annotations

import time
from pathlib import Path

import codesign as cd

ROOT = Path(__file__).resolve().parents[1]


def main():
    problem = cd.load_problem(ROOT / "problems" / "reference.yaml", [
        "design.k_plus=[700,700,700,700]", "design.k_minus=[100,100,100,100]"])
    base = cd.SolveOptions(free=("design.k_plus", "design.k_minus"))
    cd.solve(problem, base.replace(multistart=0, ipopt={"max_iter": 1}))    # caches, not timed
    walls = {}
    for name, opts in (("screened (default)", base),
                       ("unscreened", base.replace(screen_steps_per_cycle=None))):
        t0 = time.perf_counter()
        sol = cd.solve(problem, opts)
        walls[name] = time.perf_counter() - t0
        won = next(s["from"] for s in sol.starts if s["won"])
        k = " ".join(f"{v:.2f}" for v in sol.design.values())
        print(f"{name}: {walls[name]:.1f} s; Δx {sol.cycle_displacement_cm:.5f} cm/cycle, "
              f"⟨T²⟩ {sol.torque_cost_N2cm2:.1f} N²·cm², {sol.status}, "
              f"{'verified' if sol.verified else 'NOT verified'}; iterations {sol.iterations}; "
              f"won: {won}; design [N·cm/rad] {k}", flush=True)
        for o in sol.optima:
            print(f"    optimum {o['cycle_displacement_cm']:.5f} cm/cycle, "
                  f"{o['torque_cost_N2cm2']:.1f} N²·cm², {o['starts']} start(s) on 400 steps")
        if sol.screening:
            best = max(s["cycle_displacement_cm"] for s in sol.screening)
            hits = sum(s["cycle_displacement_cm"] > best - 1e-4 for s in sol.screening)
            print(f"    screening: best {best:.5f} cm/cycle on 200 steps, reached by {hits} of "
                  f"{len(sol.screening)} starts")
    a, b = walls.values()
    print(f"wall time screened / unscreened: {a:.1f} / {b:.1f} s = {a / b:.2f}")


if __name__ == "__main__":
    main()
