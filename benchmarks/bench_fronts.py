"""Benchmark: IPOPT's Pareto front against pymoo's NSGA-II front, 8 stiffnesses, one run.

    python benchmarks/bench_fronts.py [--points 20] [--generations 200] [--unscreened]
                                      [--ipopt-only]

IPOPT: the ε-constraint front (``codesign.pareto_front``, default options: multistart at the
two ends, each budget point warm-started from its neighbour, slack points retried). NSGA-II:
the paper's budget (population 80, 200 generations) on (Δx, ⟨T²⟩) of the third cycle. Both fronts
re-evaluated by the forward simulator on the limit cycle and scored by hypervolume (reference
Δx = 0, ⟨T²⟩ = 20 000 N²·cm²). Prints both hypervolumes, wall times and their ratios.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import codesign as cd
from codesign.baselines import hypervolume, nsga2_baseline
from codesign.cli import _reevaluate
from codesign.executor import local_executor
from codesign.fronts import family_problem
from codesign.nlp import DesignSpace

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=20)
    ap.add_argument("--generations", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--unscreened", action="store_true",
                    help="search the max-Δx end's further starts on the solve's own grid "
                         "(screen_steps_per_cycle=None, the default before screening)")
    ap.add_argument("--ipopt-only", action="store_true", help="skip the NSGA-II front")
    args = ap.parse_args()
    ref = cd.load_problem(ROOT / "problems" / "reference.yaml")
    pr, opts = family_problem(ref, "joint-wise asymmetric")
    if args.unscreened:
        opts = opts.replace(screen_steps_per_cycle=None)
    cd.solve(pr, opts.replace(ipopt={"max_iter": 1}, multistart=0))       # caches, not timed
    t0 = time.perf_counter()
    front = cd.pareto_front(pr, opts, args.points, progress=lambda m: print(
        f"  [ipopt {time.perf_counter() - t0:6.1f} s]", m, flush=True))
    t_ip = time.perf_counter() - t0
    ok = [p for p in front.points if p.success and p.verified]
    hv_ip = hypervolume([p.cycle_displacement_cm for p in ok], [p.torque_cost_N2cm2 for p in ok])
    print(f"IPOPT front: {len(front.points)} points, {len(ok)} verified, {t_ip:.1f} s, "
          f"hypervolume {hv_ip:.6g}")
    if args.ipopt_only:
        return
    t0 = time.perf_counter()
    nsga = nsga2_baseline(pr, opts.free, generations=args.generations, seed=args.seed,
                          progress=lambda m: print("  [nsga2]", m, flush=True))
    t_ns = time.perf_counter() - t0
    space = DesignSpace.from_problem(pr, opts)
    tasks = [(pr, space.overrides(d), opts.steps_per_cycle) for d in nsga.d]
    with local_executor(None, tasks=len(tasks)) as ex:
        lcs = list(ex.map(_reevaluate, tasks))
    hv_ns = hypervolume([lc[0] for lc in lcs], [lc[1] for lc in lcs])
    print(f"NSGA-II: {nsga.nfev} simulations, {len(lcs)} front designs, {t_ns:.1f} s, "
          f"limit-cycle hypervolume {hv_ns:.6g}")
    print(f"hypervolume IPOPT / NSGA-II: {hv_ip / hv_ns:.3f} (goal >= 1)")
    print(f"wall time IPOPT / NSGA-II: {t_ip / t_ns:.4f} (goal <= 0.02)")
    best_ip = max(ok, key=lambda p: p.cycle_displacement_cm)
    best_ns = max(lcs, key=lambda lc: lc[0])
    print(f"largest Δx: IPOPT {best_ip.cycle_displacement_cm:.4f} cm/cycle at ⟨T²⟩ "
          f"{best_ip.torque_cost_N2cm2:.1f}; NSGA-II {best_ns[0]:.4f} at {best_ns[1]:.1f}")


if __name__ == "__main__":
    main()
