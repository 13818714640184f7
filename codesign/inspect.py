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
                    "stored": "lower triangle" if hess.is_tril() else "full"},
    }, jac, hess


def spy_figure(jac: ca.Sparsity, hess: ca.Sparsity, title: str = ""):
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(10, 5))
    for ax, sp, name in ((axs[0], jac, "constraint Jacobian"), (axs[1], hess,
                                                                 "Lagrangian Hessian")):
        r, c = sp.get_triplet()
        ax.plot(c, r, ",", color="k")
        ax.set_xlim(-0.5, sp.size2() - 0.5)
        ax.set_ylim(sp.size1() - 0.5, -0.5)
        ax.set_title(f"{name}: {sp.size1()}×{sp.size2()}, {sp.nnz()} non-zeros", fontsize=9)
        ax.set_xlabel("variable index")
        ax.set_ylabel("row index")
    fig.suptitle(title, fontsize=9)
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
