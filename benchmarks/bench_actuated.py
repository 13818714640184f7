"""Benchmark: the fully actuated limb's NLP, exact Hessian against limited memory (one run).

    python benchmarks/bench_actuated.py [--N 400] [--resolves 0]

The reference problem with ``mechanism.actuation: all`` (4 distal joints × 12 knots): the
maximum Δx per cycle from the straight limb, then the budgets 15 238, 7 619, 6 317 and
3 809 N²·cm² (2, 1, 0.83 and 0.5 × the hard-stop reference's ⟨T²⟩; 6 317 is the best compliant
design's cost), each warm-started from the last converged point, once with IPOPT's exact
Hessian (:meth:`codesign.actuated.ActuatedCycle.hessian`) and once with its limited-memory
approximation. Prints, per point and Hessian: status, verified, Δx [cm/cycle], ⟨ΣT²⟩
[N²·cm²], IPOPT iterations and wall time [s], and the totals' ratio exact / limited memory.
``--resolves`` (default 0 here, 3 in ``codesign fronts``) repeats a converged solve from its
own optimum while Δx rises.
"""
from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

import codesign as cd
from codesign.actuated import ActuatedCycle

ROOT = Path(__file__).resolve().parents[1]
BUDGETS = (15238.0, 7619.0, 6317.0, 3809.0)


def run(problem, N, hessian, resolves):
    cyc = ActuatedCycle(problem, N, hessian=hessian)
    rows, prev = [], None
    for b in (None, *BUDGETS):
        t0 = time.perf_counter()
        pt, c = cyc.solve(b, prev, resolves=resolves)
        iters = int(re.search(r"after (\d+) iterations", pt.message).group(1))
        rows.append((b, pt, iters, time.perf_counter() - t0))
        if pt.success:
            prev = c
        print(f"  {hessian:>14} {'max' if b is None else f'≤ {b:.0f}':>8}: {pt.status}, "
              f"verified {pt.verified}, Δx {pt.cycle_displacement_cm:.4f} cm, "
              f"{iters} it, {rows[-1][3]:.1f} s", flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=400)
    ap.add_argument("--resolves", type=int, default=0)
    args = ap.parse_args()
    pr = cd.load_problem(ROOT / "problems" / "reference.yaml").replace(
        **{"mechanism.actuation": "all"})
    out = {h: run(pr, args.N, h, args.resolves) for h in ("limited-memory", "exact")}
    print(f"\nfully actuated reference, N = {args.N}, 4 × 12 knots, resolves = {args.resolves}")
    print(f"{'⟨ΣT²⟩ budget':>14} {'Hessian':>15} {'status':>28} {'verified':>8} "
          f"{'Δx [cm/cycle]':>13} {'⟨ΣT²⟩ [N²·cm²]':>15} {'iterations':>10} {'wall [s]':>8}")
    for h, rows in out.items():
        for b, pt, iters, wall in rows:
            print(f"{'max' if b is None else f'{b:.0f}':>14} {h:>15} {pt.status:>28} "
                  f"{str(pt.verified):>8} {pt.cycle_displacement_cm:13.4f} "
                  f"{pt.torque_cost_N2cm2:15.1f} {iters:10d} {wall:8.1f}")
    tot = {h: sum(r[3] for r in rows) for h, rows in out.items()}
    conv = {h: sum(r[1].verified for r in rows) for h, rows in out.items()}
    print(f"\nverified: exact {conv['exact']} of {len(BUDGETS) + 1}, limited memory "
          f"{conv['limited-memory']} of {len(BUDGETS) + 1}; wall time exact {tot['exact']:.1f} s, "
          f"limited memory {tot['limited-memory']:.1f} s, ratio "
          f"{tot['exact'] / tot['limited-memory']:.2f}")


if __name__ == "__main__":
    main()
