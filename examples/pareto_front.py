"""A Pareto front of displacement per cycle against torque cost, saved, loaded back, and drawn
over a second design family.

    python examples/pareto_front.py [--points 6] [--steps 400] [--out results/example_front]

1. The uniform family (one k− for every joint, k+ = 700 N·cm/rad): an ε-constraint front.
2. Saved as a bundle (pareto.json, pareto.csv, pareto.png, problem.yaml) and read back with
   ``codesign.load_result`` — the object a later script would start from.
3. The per-joint family (four k− free) on the same axes: what joint-wise compliance buys.
"""
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import codesign as cd  # noqa: E402
from codesign.plots import plot_front  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--points", type=int, default=6, help="points per front (>= 2)")
ap.add_argument("--steps", type=int, default=400, help="time steps per cycle of the NLP")
ap.add_argument("--multistart", type=int, default=cd.SolveOptions().multistart,
                help="further seeded starts of each cold solve")
ap.add_argument("--out", default=str(ROOT / "results" / "example_front"))
args = ap.parse_args()

problem = cd.load_problem(ROOT / "problems" / "reference.yaml")
options = cd.SolveOptions(free=("design.k_minus",), steps_per_cycle=args.steps,
                          multistart=args.multistart)

uniform = cd.pareto_front(problem, options, points=args.points,
                          progress=lambda msg: print("[uniform]", msg))
uniform.save(Path(args.out) / "uniform")
uniform = cd.load_result(Path(args.out) / "uniform")          # back from disk

per_joint = cd.pareto_front(problem.replace(**{"design.k_minus": [100.0] * 4}), options,
                            points=args.points, progress=lambda msg: print("[per joint]", msg))
per_joint.save(Path(args.out) / "per_joint")

fig, ax = plt.subplots(figsize=(6.5, 4.5))
plot_front(uniform, ax=ax, label="uniform k− (1 variable), loaded from disk")
plot_front(per_joint, ax=ax, label="k− per joint (4 variables)")
ax.legend(fontsize=8)
fig.savefig(Path(args.out) / "overlay.png", dpi=130, bbox_inches="tight")

for name, front in (("uniform", uniform), ("per joint", per_joint)):
    ok = [p for p in front.points if p.success and p.verified]
    best = max(ok, key=lambda p: p.cycle_displacement_cm) if ok else None
    print(f"{name}: {len(ok)}/{len(front.points)} points verified; best Δx "
          f"{best.cycle_displacement_cm:.4f} cm at ⟨T²⟩ {best.torque_cost_N2cm2:.5g} N²·cm²"
          if best else f"{name}: no verified point")
print(f"written to {args.out}/ (overlay.png)")
