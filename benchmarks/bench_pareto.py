"""Benchmark: one Pareto front solved warm (each point from its neighbour) and cold.

    python benchmarks/bench_pareto.py [--points 20] [--family uniform|joint-wise]

Prints total IPOPT iterations and wall time of each, their ratio, and whether every point is a
verified optimum.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from codesign.fronts import family_problem
from codesign.pareto import pareto_front
from codesign.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=20)
    ap.add_argument("--family", choices=["uniform", "joint-wise"], default="joint-wise")
    args = ap.parse_args()
    ref = load_problem(ROOT / "problems" / "reference.yaml")
    pr, opts = family_problem(ref, "joint-wise asymmetric" if args.family == "joint-wise"
                              else "uniform asymmetric")
    pareto_front(pr, opts.replace(ipopt={"max_iter": 1}), 2)   # caches, not timed
    fronts = {}
    for mode in ("warm", "cold"):
        f = pareto_front(pr, opts, args.points, warm=(mode == "warm"),
                         progress=lambda m, mode=mode: print(f"  [{mode}] {m}", flush=True))
        ok = sum(p.success and p.verified for p in f.points)
        fronts[mode] = f
        print(f"{mode}: {f.iterations} IPOPT iterations, {f.wall_time_s:.1f} s, "
              f"{ok}/{len(f.points)} points verified optima")
    w, c = fronts["warm"], fronts["cold"]
    print(f"iterations cold / warm: {c.iterations} / {w.iterations} = "
          f"{c.iterations / max(w.iterations, 1):.2f}x (target >= 3x)")
    print(f"wall time cold / warm: {c.wall_time_s:.1f} / {w.wall_time_s:.1f} s = "
          f"{c.wall_time_s / w.wall_time_s:.2f}x")


if __name__ == "__main__":
    main()
