"""Benchmark: how often does a single start reach the best known optimum? (8 stiffnesses)

    python benchmarks/bench_multistart.py [--starts 20] [--seed 0] [--workers 2]

Solves the 8-variable co-design (k+ and k− per passive joint, reference problem, N = 400) from
``--starts`` seeded Latin-hypercube starting designs, one single-start solve each (on local
processes), then groups the results into distinct local optima (designs within 1e-3 of the
scaled range and Δx within 1e-6 cm) and prints a table: each optimum's Δx, ⟨T²⟩, design and how
many starts reached it, the fraction p of starts that reached the best, and the multistart size
K for which a miss of the best by every start, (1 − p)^K, is below 5 %.
"""
from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import codesign as cd
from codesign.nlp import DesignSpace

ROOT = Path(__file__).resolve().parents[1]
OPTS = cd.SolveOptions(free=("design.k_plus", "design.k_minus"), multistart=0)
STEPS = 400


def base():
    return cd.load_problem(ROOT / "problems" / "reference.yaml", [
        "design.k_plus=[700,700,700,700]", "design.k_minus=[100,100,100,100]"])


def _set_steps(n):
    global STEPS
    STEPS = n


def one(d):
    problem = base()
    space = DesignSpace.from_problem(problem, OPTS)
    start = problem.replace(**space.overrides(d))
    t0 = time.perf_counter()
    sol = cd.solve(start, OPTS.replace(steps_per_cycle=STEPS))
    return dict(d_start=d, ok=sol.success, status=sol.status, dx=sol.cycle_displacement_cm,
                t2=sol.torque_cost_N2cm2, d=sol.warm_start.d if sol.warm_start else None,
                design=sol.design, wall=time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--steps", type=int, default=400, help="steps per cycle of the NLP")
    args = ap.parse_args()
    global STEPS
    STEPS = args.steps
    rng = np.random.default_rng(args.seed)
    n, nd = args.starts, 8
    u = (rng.permuted(np.tile(np.arange(n), (nd, 1)), axis=1).T + rng.uniform(size=(n, nd))) / n
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers, initializer=_set_steps, initargs=(args.steps,)) as ex:
        rows = list(ex.map(one, list(u)))
    wall = time.perf_counter() - t0
    optima = []
    for r in rows:
        if not r["ok"]:
            continue
        for o in optima:
            if np.max(np.abs(o["d"] - r["d"])) < 1e-3 and abs(o["dx"] - r["dx"]) < 1e-6:
                o["count"] += 1
                break
        else:
            optima.append({**r, "count": 1})
    optima.sort(key=lambda o: -o["dx"])
    print(f"{n} single-start solves in {wall:.1f} s on {args.workers} workers "
          f"({np.mean([r['wall'] for r in rows]):.2f} s per solve)")
    print(f"{'Δx [cm/cycle]':>14} {'⟨T²⟩ [N²·cm²]':>14} {'starts':>7}  design [N·cm/rad]")
    for o in optima:
        des = " ".join(f"{k.replace('k_', '')}={v:.1f}" for k, v in o["design"].items())
        print(f"{o['dx']:14.5f} {o['t2']:14.1f} {o['count']:7d}  {des}")
    failed = [r for r in rows if not r["ok"]]
    for r in failed:
        print(f"  failed or unverified: {r['status']}, Δx {r['dx']}")
    p = optima[0]["count"] / n if optima else 0.0
    K = math.ceil(math.log(0.05) / math.log(1 - p)) if 0 < p < 1 else (1 if p == 1 else None)
    print(f"fraction of single starts reaching the best ({optima[0]['dx']:.5f} cm/cycle): "
          f"{p:.2f}; starts for P(miss) <= 5 %: {K}")


if __name__ == "__main__":
    main()
