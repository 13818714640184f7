"""Inspect the symbolic model: the residual's inputs and outputs, its Jacobian's sparsity, and
a round trip through a serialised ``.casadi`` file.

    python examples/inspect_model.py [--out results/example_inspect]
"""
import argparse
from pathlib import Path

import casadi as ca
import numpy as np

import codesign as cd
from codesign.model import build_model, params_from_problem

ROOT = Path(__file__).resolve().parents[1]

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--out", default=str(ROOT / "results" / "example_inspect"))
args = ap.parse_args()

problem = cd.load_problem(ROOT / "problems" / "reference.yaml")
model = build_model(problem)
R = model.residual                      # quasi-static balance on (x, q): [N; N·cm]
print(f"{R.name()}: {R.n_in()} inputs, {R.n_out()} output")
for i in range(R.n_in()):
    print(f"  in  {R.name_in(i):>8} {R.size1_in(i)}x{R.size2_in(i)}")
print(f"  out {R.name_out(0):>8} {R.size1_out(0)}x{R.size2_out(0)}")

# Jacobian of R with respect to the velocities ẏ: which balances depend on which rates
y, yd = ca.SX.sym("y", model.ny), ca.SX.sym("ydot", model.ny)
phi, phid, p = ca.SX.sym("phi1"), ca.SX.sym("phi1dot"), ca.SX.sym("p", model.layout.size)
J = ca.jacobian(R(y, yd, phi, phid, p), yd)
print(f"dR/dydot: {J.size1()}x{J.size2()}, {J.nnz()} structural non-zeros")
print(J.sparsity().spy() or "", end="")

out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)
R.save(str(out / "residual.casadi"))
loaded = ca.Function.load(str(out / "residual.casadi"))

rng = np.random.default_rng(0)
args_ = (rng.normal(size=model.ny), rng.normal(size=model.ny) * 5, 1.0, 5.4,
         params_from_problem(problem))
a, b = np.asarray(R(*args_)).ravel(), np.asarray(loaded(*args_)).ravel()
print("residual at a random state, in memory:", np.round(a, 6))
print("the same from residual.casadi:        ", np.round(b, 6))
print(f"largest difference: {np.max(np.abs(a - b)):.1e}")
