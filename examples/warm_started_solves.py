"""A chain of co-design solves along the body drag, each warm-started from the previous one.

    python examples/warm_started_solves.py [--drags 0,2,4,6] [--free design.k_minus] [--steps 400]

At every body drag F_b the joint stiffnesses are re-optimised twice: cold (from the problem's
own design) and warm (from the previous drag's solution: its design, cycle and multipliers, a
typed ``codesign.WarmStart``). Prints both iteration counts, wall times and the optima.
"""
import argparse
from pathlib import Path

import codesign as cd

ROOT = Path(__file__).resolve().parents[1]

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--drags", default="0,2,4,6", help="body drags F_b [N], comma-separated")
ap.add_argument("--free", action="append", default=None, help="design field(s) to optimise")
ap.add_argument("--steps", type=int, default=400, help="time steps per cycle of the NLP")
ap.add_argument("--multistart", type=int, default=cd.SolveOptions().multistart,
                help="further seeded starts of each cold solve")
args = ap.parse_args()

problem = cd.load_problem(ROOT / "problems" / "reference.yaml",
                          ["design.k_minus=[100,100,100,100]"])
options = cd.SolveOptions(free=tuple(args.free or ["design.k_minus"]),
                          steps_per_cycle=args.steps,
                          multistart=args.multistart)

print(f"{'F_b [N]':>8} {'cold it':>8} {'warm it':>8} {'cold [s]':>9} {'warm [s]':>9} "
      f"{'Δx [cm/cycle]':>14}  status, design")
previous = None
for drag in (float(v) for v in args.drags.split(",")):
    pr = problem.replace(**{"body.drag_N": drag})
    cold = cd.solve(pr, options)
    warm = cd.solve(pr, options, warm_start=previous.warm_start) if previous else cold
    design = ", ".join(f"{k} {v:.1f}" for k, v in warm.design.items())
    print(f"{drag:8.1f} {cold.iterations['total']:8d} {warm.iterations['total']:8d} "
          f"{cold.wall_time_s:9.2f} {warm.wall_time_s:9.2f} {warm.cycle_displacement_cm:14.4f}  "
          f"{warm.status}{'' if warm.verified else ' NOT verified'}, {design}")
    previous = warm if warm.success else cold
