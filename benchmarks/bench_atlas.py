"""Benchmark: a 16-point atlas on a 2-worker Dask LocalCluster against the same atlas serially.

    python benchmarks/bench_atlas.py [--workers 2] [--free design.k_minus] [--multistart 0]

Grid: body drag 0…22 N × depth scale 0.5…2 (4 × 4), reference problem, N = 400, the given free
fields (default: the uniform k−). Both runs solve every point (nothing stored between them);
the serial one in this process, the other on a ``LocalCluster`` started inside the timed part
(its start-up is part of the cost a user pays). Prints both wall times, the speedup, and the
largest difference between the two tables' Δx (they must agree to round-off).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import codesign as cd
from codesign.atlas import atlas
from codesign.executor import SerialExecutor, executor_from

ROOT = Path(__file__).resolve().parents[1]
GRID = ["body.drag_N=0:22:4", "medium.depth_scale=0.5:2:4"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--free", action="append", default=None)
    ap.add_argument("--multistart", type=int, default=0)
    args = ap.parse_args()
    problem = cd.load_problem(ROOT / "problems" / "reference.yaml")
    opts = cd.SolveOptions(free=tuple(args.free or ["design.k_minus"]),
                           multistart=args.multistart)
    # warm the model compilation cache first, so neither run pays for compiling
    cd.solve(problem, opts.replace(multistart=0))
    t0 = time.perf_counter()
    a = atlas(problem, opts, GRID, executor=SerialExecutor())
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    with executor_from(f"local:{args.workers}") as ex:
        b = atlas(problem, opts, GRID, executor=ex)
    t_dask = time.perf_counter() - t0
    dx = max(abs(a.rows[i]["cycle_displacement_cm"] - b.rows[i]["cycle_displacement_cm"])
             for i in a.rows)
    ok = sum(a.ok(i) for i in a.rows)
    print(f"16-point atlas, free {', '.join(opts.free)}, multistart {opts.multistart} at the "
          f"seed, N = {opts.steps_per_cycle}; {ok}/16 points verified")
    print(f"{'run':<28}{'wall [s]':>10}")
    print(f"{'serial (this process)':<28}{t_serial:>10.1f}")
    print(f"{f'Dask LocalCluster, {args.workers} workers':<28}{t_dask:>10.1f}")
    print(f"speedup {t_serial / t_dask:.2f}x (goal >= 1.7x on 2 cores); largest Δx difference "
          f"between the tables {dx:.2e} cm")


if __name__ == "__main__":
    main()
