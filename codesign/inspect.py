"""Symbolic model inspection: the CasADi functions, the cycle NLP's size and sparsity, exports.

``codesign inspect PROBLEM.yaml [--free …] [--export DIR]`` lists every model function with its
inputs and outputs (names, sizes), the joint NLP's numbers of variables and constraints, the
non-zeros of its constraint Jacobian and of its Lagrangian Hessian (with a spy plot), and can
export the functions as CasADi serialisations (``*.casadi``, loadable with
``casadi.Function.load``) and as generated C code (``model.c``).
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import casadi as ca

from .model import build_model
from .problem import Problem


def function_table(fun: ca.Function) -> dict:
    def io(n, name, size):
        return [{"name": name(i), "shape": list(size(i))} for i in range(n)]
    return {"name": fun.name(),
            "inputs": io(fun.n_in(), fun.name_in, fun.size_in),
            "outputs": io(fun.n_out(), fun.name_out, fun.size_out),
            "nodes": int(fun.n_nodes()) if hasattr(fun, "n_nodes") else None}


def model_functions(problem: Problem) -> dict[str, ca.Function]:
    m = build_model(problem)
    return {f.name(): f for f in (m.residual, m.torque, m.step_residual, m.step_jacobian,
                                  m.joints, m.element_forces)}


def nlp_structure(problem: Problem, options):
    """Sizes and sparsity patterns of the joint cycle NLP (variables (w, d))."""
    from .nlp import joint
    from .nlp.cycle import CycleEquations
    from .nlp.design import DesignSpace
    space = DesignSpace.from_problem(problem, options)
    eq = CycleEquations(problem, space, options.steps_per_cycle)
    S = joint.build_joint(eq, options.objective_entry, dict(options.ipopt)).solver
    jac = S.get_function("nlp_jac_g").sparsity_out(1)
    hess = S.get_function("nlp_hess_l").sparsity_out(0)
    return {
        "steps_per_cycle": eq.N,
        "free": list(space.names),
        "variables": int(S.size_in(0)[0]),
        "constraints": int(S.size_in(4)[0]),
        "jacobian": {"shape": [jac.size1(), jac.size2()], "nnz": int(jac.nnz())},
        "hessian": {"shape": [hess.size1(), hess.size2()], "nnz": int(hess.nnz()),
                    "stored": ("upper triangle" if hess.is_triu() else "lower triangle"
                               if hess.is_tril() else "full")},
        "blocks": {"cycle_variables": int(eq.layout.size), "design_variables": list(space.names),
                   "cycle_equations": int(eq.n_eq)},
    }, jac, hess


def spy_figure(jac: ca.Sparsity, hess: ca.Sparsity, title: str = "", blocks: dict | None = None):
    """Spy plots of the joint NLP's constraint Jacobian and Lagrangian Hessian, with the
    variable blocks (the cycle w, the design d) and the row blocks (cycle equations, then the
    running sum and constraint rows) marked, the design columns named."""
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(12, 5.5))
    stored = ("upper triangle" if hess.is_triu() else "lower triangle" if hess.is_tril()
              else "full")
    for ax, sp, name in ((axs[0], jac, "constraint Jacobian ∂g/∂(w, d)"),
                         (axs[1], hess, f"Lagrangian Hessian ∇²L, {stored} stored")):
        r, c = sp.get_triplet()
        ax.plot(c, r, ",", color="k")
        ax.set_xlim(-0.5, sp.size2() - 0.5)
        ax.set_ylim(sp.size1() - 0.5, -0.5)
        ax.set_title(f"{name}: {sp.size1()}×{sp.size2()}, {sp.nnz()} non-zeros", fontsize=9,
                     pad=16)
        ax.set_xlabel("variable index (w: cycle states and scaled velocities | d: design)")
        ax.set_ylabel("row index" if sp is jac else "variable index")
        if blocks:
            nw, names = blocks["cycle_variables"], blocks["design_variables"]
            ax.axvline(nw - 0.5, color="C0", lw=0.8)
            if sp is jac:
                ax.axhline(blocks["cycle_equations"] - 0.5, color="C1", lw=0.8)
                ax.text(1.01, blocks["cycle_equations"] / 2 / sp.size1(), "cycle\nequations",
                        transform=ax.transAxes, fontsize=7, color="C1", va="center")
            else:
                ax.axhline(nw - 0.5, color="C0", lw=0.8)
            ax.text(nw / 2 / sp.size2(), 1.01, "w (cycle)", transform=ax.transAxes,
                    fontsize=7, color="C0", ha="center", va="bottom")
            ax.text(1.0, 1.01, f"d: {', '.join(names)}" if len(names) <= 4 else
                    f"d: {len(names)} design values", transform=ax.transAxes, fontsize=7,
                    color="C0", ha="right", va="bottom")
    fig.suptitle(title, fontsize=9, y=1.03)
    fig.tight_layout()
    return fig


def export(funcs: dict[str, ca.Function], out_dir: str | Path) -> list[Path]:
    """Serialise each function to NAME.casadi and generate C code for all in model.c and
    model.h, written as one whole folder (:func:`codesign.results.write_bundle`: an interrupted
    export leaves the earlier one, a folder of other files is refused)."""
    from .results import write_bundle
    files = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, f in funcs.items():
            f.save(os.path.join(tmp, f"{name}.casadi"))
            files[f"{name}.casadi"] = Path(tmp, f"{name}.casadi").read_bytes()
        cg = ca.CodeGenerator("model.c", {"with_header": True})
        for f in funcs.values():
            cg.add(f)
        cg.generate(tmp + os.sep)
        for fn in ("model.c", "model.h"):
            files[fn] = Path(tmp, fn).read_bytes()
    write_bundle(out_dir, files)
    return [Path(out_dir) / n for n in files]
