"""Benchmark: IPOPT's default co-design against the paper's evolutionary baseline, same physics.

    python benchmarks/bench_baseline.py [--generations 200] [--seed 0]

Both on the reference model with its fold contact (a joint cannot pass its neighbour, in the
simulator and in the NLP alike), in one process: IPOPT's *default* solve of the 8 stiffnesses
(k+ and k− per joint, from the uniform design k+ = 700, k− = 100; 1 + 24 seeded starts on local
processes) and differential evolution with the paper's GA budget (population 80, 200
generations, fitness = third-cycle displacement from the straight start, on local processes).
Both designs are then re-evaluated by the same forward simulator: third-cycle displacement (the
GA's fitness) and the limit-cycle displacement per cycle (the NLP's objective). Prints wall
times, evaluations, the designs and the ratios.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from codesign.baselines import evolutionary_baseline
from codesign.nlp import DesignSpace, SolveOptions, solve
from codesign.problem import load_problem
from codesign.simulate import limit_cycle, simulate

ROOT = Path(__file__).resolve().parents[1]
OPTS = SolveOptions(free=("design.k_plus", "design.k_minus"))


def reevaluate(problem, space, d):
    pr = problem.replace(**space.overrides(d))
    third = simulate(pr, cycles=3).cycle_displacement_cm[2]
    lc = limit_cycle(pr, steps_per_cycle=OPTS.steps_per_cycle)
    qmax = float(np.rad2deg(np.abs(lc.last.trajectory.q).max()))
    return third, lc.cycle_displacement_cm, lc.converged, qmax


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--generations", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    pr = load_problem(ROOT / "problems" / "reference.yaml", [
        "design.k_plus=[700,700,700,700]", "design.k_minus=[100,100,100,100]"])
    space = DesignSpace.from_problem(pr, OPTS)
    solve(pr, OPTS.replace(ipopt={"max_iter": 1}, multistart=0))   # compile/caches, not timed
    t0 = time.perf_counter()
    sol = solve(pr, OPTS)
    t_ipopt = time.perf_counter() - t0
    print(f"IPOPT default solve ({1 + OPTS.multistart} starts): {sol.status}, "
          f"verified={sol.verified}, {sol.iterations['total']} iterations, {t_ipopt:.1f} s")
    for o in sol.optima:
        print(f"  optimum {o['cycle_displacement_cm']:.5f} cm/cycle, ⟨T²⟩ "
              f"{o['torque_cost_N2cm2']:.1f} N²·cm², reached by {o['starts']} start(s)")
    t0 = time.perf_counter()
    de = evolutionary_baseline(pr, OPTS.free, generations=args.generations, seed=args.seed,
                               progress=lambda m: print("  DE", m, flush=True))
    t_de = time.perf_counter() - t0
    print(f"DE: {de.nfev} simulations, population {de.population}, "
          f"{de.generations} generations, {t_de:.1f} s")
    ip3, iplc, ipconv, ipq = reevaluate(pr, space, sol.warm_start.d)
    de3, delc, deconv, deq = reevaluate(pr, space, de.d)
    print("re-evaluated by the forward simulator (N = 400):")
    print(f"  {'':6} {'3rd-cycle Δx [cm]':>18} {'limit-cycle Δx [cm/cycle]':>26} "
          f"{'max |q| [deg]':>14} {'wall [s]':>9}")
    print(f"  {'IPOPT':6} {ip3:18.4f} {iplc:26.4f} {ipq:14.1f} {t_ipopt:9.1f}")
    print(f"  {'DE':6} {de3:18.4f} {delc:26.4f} {deq:14.1f} {t_de:9.1f}")
    print(f"  (same physics: the fold contact stops every joint at "
          f"{pr.mechanism.fold_limit_deg:g} deg in the simulator and in the NLP)")
    print(f"  IPOPT design: { {k: round(v, 2) for k, v in sol.design.items()} }")
    print(f"  DE design:    { {k: round(v, 2) for k, v in de.design.items()} }")
    print(f"IPOPT wall time / DE wall time: {t_ipopt / t_de:.4f} (goal <= 0.01)")
    print(f"IPOPT at least DE's best: limit cycle {iplc >= delc - 1e-9} "
          f"({iplc:.4f} vs {delc:.4f} cm/cycle); third cycle {ip3 >= de3 - 1e-9}")


if __name__ == "__main__":
    main()
