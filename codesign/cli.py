"""Command line: parse → load problem → library call → write results/. Thin by design.

Exit codes: 0 success; 2 bad input (nothing written); 3 the computation ran but did not succeed
(its summary, marked ``success: false``, is written); 130 interrupted (Ctrl-C; nothing written).
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from .problem import ProblemError, load_problem, split_overrides, unit_of


def _add_problem_args(p: argparse.ArgumentParser):
    p.add_argument("problem", help="problem YAML file (e.g. problems/reference.yaml)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="dotted.key=VALUE", help="override a field (YAML-parsed value)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", default=None, help="output folder (default results/<name>/<command>/<run id>, "
                        "with results/<name>/<command>/latest pointing at the newest)")
    p.add_argument("--no-plot", action="store_true", help="write no figure (faster for scripts)")


def _add_scheduler(p: argparse.ArgumentParser):
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="where independent tasks run: tcp://HOST:PORT (a running Dask "
                        "scheduler), local:N (a Dask LocalCluster of N workers) or serial; "
                        "default: $CODESIGN_SCHEDULER, else local processes on all cores")


def _executor(args):
    """The executor ``--scheduler`` names, as a context manager yielding it (None: the
    library's default, local processes)."""
    import contextlib

    from .executor import executor_from, executor_spec
    spec = executor_spec(getattr(args, "scheduler", None))
    return contextlib.nullcontext(None) if spec is None else executor_from(spec)


def _objective_names():
    from .nlp.objectives import OBJECTIVES
    return list(OBJECTIVES)


class _DefaultsFormatter(argparse.HelpFormatter):
    """Help with each option's default appended, where it has one and the text does not
    already say it."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if "default" in text or d in (None, False, [], argparse.SUPPRESS) or not action.option_strings:
            return text
        return f"{text} (default: {d})"


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    ap = argparse.ArgumentParser(
        prog="codesign",
        description="Design compliant robot limbs that swim through sand or viscous fluids: "
                    "simulate a design, co-design joint stiffnesses with IPOPT, trace Pareto "
                    "fronts of displacement against torque cost, and reproduce the paper's "
                    "studies. Each command writes its results under results/.",
        epilog="Exit codes: 0 success; 2 bad input (one line, nothing written); 3 the "
               "computation ran but did not succeed (its result, marked failed, is written); "
               "130 interrupted. Start with: codesign solve problems/reference.yaml",
        formatter_class=_DefaultsFormatter)
    ap.add_argument("--version", action="version", version=f"codesign {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def _p(name, **kw):                       # every command's --help shows its defaults
        return sub.add_parser(name, formatter_class=_DefaultsFormatter, **kw)
    s = _p("simulate", help="forward-simulate a design (implicit Euler)")
    _add_problem_args(s)
    s.add_argument("--halving", action="store_true",
                   help="also run with half the step and report the change of the figures")
    s.add_argument("--animate", action="store_true",
                   help="also write simulate.gif: the limb over the last cycles")
    w = _p("sweep", help="one-parameter sweep of the simulator, over all cores")
    _add_problem_args(w)
    w.add_argument("--param", required=True, help="dotted field to sweep, e.g. design.k_minus")
    w.add_argument("--values", required=True, help="start:stop:step, a comma list or [a, b]")
    w.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    _add_scheduler(w)
    o = _p("solve", help="co-design: IPOPT over the periodic cycle and the design")
    _add_problem_args(o)
    o.add_argument("--free", action="append", default=[], metavar="dotted.key",
                   help="free a design field (repeatable): a scalar field frees one uniform "
                        "value, a list one value per joint")
    o.add_argument("--warm-start", default=None, metavar="FILE",
                   help="solution.npz (or its folder) of an earlier solve")
    o.add_argument("--objective", default=None, metavar="NAME",
                   help="a registered objective (default: the file's codesign.objective): "
                        + ", ".join(_objective_names()))
    o.add_argument("--budget", type=float, default=None,
                   help="with max_displacement: <T^2> <= budget [N^2·cm^2]")
    o.add_argument("--min-displacement", type=float, default=None,
                   help="with min_torque_cost: displacement per cycle >= this [cm]")
    o.add_argument("--multistart", type=int, default=None,
                   help="extra seeded starting designs (Latin hypercube)")
    o.add_argument("--animate", action="store_true",
                   help="also write solve.gif: the limb over the optimised cycle")
    _add_scheduler(o)
    i = _p("inspect", help="list the model's CasADi functions, the NLP's sparsity")
    _add_problem_args(i)
    i.add_argument("--free", action="append", default=[], metavar="dotted.key",
                   help="show the cycle NLP for these free design fields (repeatable)")
    i.add_argument("--export", default=None, metavar="DIR",
                   help="save the functions (*.casadi) and generated C code (model.c) here")
    r = _p("pareto", help="ε-constraint front of Δx/cycle vs <T^2>, warm-started")
    _add_problem_args(r)
    r.add_argument("--free", action="append", default=[], metavar="dotted.key",
                   help="free a design field (repeatable): a scalar field frees one uniform "
                        "value, a list one value per joint")
    r.add_argument("--points", type=int, default=10,
                   help="points on the front, both ends included (2 to 200; default 10)")
    r.add_argument("--cold", action="store_true", help="solve every point cold (no warm starts)")
    _add_scheduler(r)
    f = _p("fronts", help="the paper's design families on one normalised figure")
    _add_problem_args(f)
    f.add_argument("--points", type=int, default=10,
                   help="points on each family's front (2 to 200; default 10)")
    f.add_argument("--quick", action="store_true",
                   help="4 points per front, 7 hard-stop angles, single-start solves (not "
                        "quick: 286 s on 2 cores here, most of it one joint-wise budget point)")
    _add_scheduler(f)
    b = _p("baseline", help="evolutionary baselines: the paper's single-objective "
                                        "search (DE) or NSGA-II's front (pymoo)")
    _add_problem_args(b)
    b.add_argument("--free", action="append", default=[], metavar="dotted.key",
                   help="design fields the search chooses (repeatable), as for solve")
    b.add_argument("--method", choices=["de", "nsga2"], default="de",
                   help="de: differential evolution on the third-cycle Δx (default); nsga2: "
                        "pymoo's NSGA-II on (Δx, <T^2>) of the third cycle, front re-evaluated "
                        "on the limit cycle")
    b.add_argument("--generations", type=int, default=200, help="default: 200 (the paper's)")
    b.add_argument("--population", type=int, default=None,
                   help="default: the paper's min(max(10·nvars, 40), 100)")
    b.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    b.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    _add_scheduler(b)
    a = _p("atlas", help="co-design at every point of a grid of environments "
                                     "(resumable; Dask-ready)")
    _add_problem_args(a)
    a.add_argument("--grid", action="append", default=[], metavar="dotted.field=lo:hi:count",
                   help="a grid axis (repeatable): count values from lo to hi, or a,b,c; "
                        "e.g. --grid body.drag_N=0:22:12 --grid medium.depth_scale=0.25:2:8")
    a.add_argument("--free", action="append", default=[], metavar="dotted.key",
                   help="design fields chosen at every point (as for solve)")
    a.add_argument("--multistart", type=int, default=None,
                   help="further starts of the seed point's global search (the others are "
                        "warm-started from a solved neighbour)")
    a.add_argument("--no-fixed", action="store_true",
                   help="do not compare with the paper's optimal and suboptimal designs")
    _add_scheduler(a)
    st = _p("study", help="one of the paper's studies: CSV + PNG + summary.md")
    st.add_argument("name", help="stiffness-sweep, joint-wise, torque-cost, body-drag, "
                                 "drag-depth, media, fabrication; all (every study, then "
                                 "REPORT.md); report (only reassemble REPORT.md)")
    st.add_argument("problem", nargs="?", default="problems/reference.yaml",
                    help="the reference problem the studies vary (default: "
                         "problems/reference.yaml)")
    st.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="dotted.key=VALUE")
    st.add_argument("--quick", action="store_true", help="coarse grids (minutes → seconds)")
    st.add_argument("--json", action="store_true")
    _add_scheduler(st)
    st.add_argument("--out", default=None,
                    help="output folder (default results/studies/NAME; for all and report: "
                         "the folder of REPORT.md, default results/, studies under studies/)")
    return ap


# the arguments already inside the problem or the options, or that do not change a result
_NOT_SETTINGS = {"command", "problem", "overrides", "free", "objective", "budget",
                 "min_displacement", "multistart", "out", "json", "no_plot", "workers",
                 "scheduler", "grid", "animate"}


def _out_dir(args, problem, command: str) -> Path:
    """``--out``, or ``results/<name>/<command>/<run id>/`` (a hash of the problem, the options
    and the command's settings; :func:`codesign.results.run_id`) with ``latest`` beside it
    pointing at the newest run once its bundle is written (:func:`main`)."""
    from .results import run_id
    if args.out:
        return Path(args.out)
    settings = {k: v for k, v in sorted(vars(args).items())
                if k not in _NOT_SETTINGS and not k.startswith("_")}
    if settings.get("warm_start"):
        settings["warm_start"] = str(Path(settings["warm_start"]).resolve())
    base = Path("results") / problem.name / command
    name = run_id(command, problem, getattr(args, "_options", None), settings)
    args._latest = (base, name)
    return base / name


def cmd_simulate(args) -> int:
    from . import results
    from .simulate import simulate
    from .resources import check_simulation
    problem = _load(args)[0]
    check_simulation(problem, written=True, halving=args.halving)
    res = simulate(problem, halving=args.halving)
    out = _out_dir(args, problem, "simulate")
    res.save(out, plot=not args.no_plot, animate=args.animate)
    summary = res.summary()
    if res.halving and res.halving.get("warning"):
        print(f"codesign: warning: {res.halving['warning']}", file=sys.stderr)
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"{problem.name}: {'converged' if res.success else 'FAILED'} — {res.message}")
        if res.success:
            cyc = ", ".join(f"{d:.4f}" for d in res.cycle_displacement_cm)
            print(f"  net displacement over {res.cycles} cycles: {res.net_displacement_cm:.4f} cm")
            print(f"  per cycle [cm]: {cyc}")
            print(f"  torque cost <T^2> over all {res.cycles} cycles (start-up included): "
                  f"{res.torque_cost_N2cm2:.6g} N^2·cm^2; over the last cycle: "
                  f"{res.last_cycle_torque_cost_N2cm2:.6g} N^2·cm^2")
            if res.halving and res.halving.get("success"):
                print(f"  step halving: Δ(net displacement) "
                      f"{100 * res.halving['rel_change_net_displacement']:.3f} %, Δ<T^2> "
                      f"{100 * res.halving['rel_change_torque_cost']:.3f} %")
        print(f"  wall time {res.wall_time_s:.2f} s; written to {out}/")
    return 0 if res.success else 3


def cmd_sweep(args) -> int:
    import matplotlib.pyplot as plt

    from . import plots, results
    from .sweep import parse_values, sweep
    problem = _load(args)[0]
    if args.workers is not None and args.workers < 1:
        raise ProblemError(f"--workers: must be an integer >= 1, got {args.workers}")
    values = parse_values(args.values)
    with _executor(args) as ex:
        res = sweep(problem, args.param, values, workers=args.workers, executor=ex)
    cols = ["value", "success", "net_displacement_cm", "third_cycle_displacement_cm",
            "torque_cost_N2cm2", "recovered_steps", "unrecovered_steps", "message"]
    csv_rows = []
    for r in res.rows:
        last = r["cycle_displacement_cm"][-1] if r["cycle_displacement_cm"] else float("nan")
        csv_rows.append([r["value"], r["success"], r["net_displacement_cm"],
                         r["third_cycle_displacement_cm"], last, r["torque_cost_N2cm2"],
                         r["recovered_steps"], r["unrecovered_steps"], r["message"]])
    header = cols[:4] + ["last_cycle_displacement_cm"] + cols[4:]
    unit = unit_of(args.param)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    vals = [v if isinstance(v, (int, float)) else float("nan") for v in values]
    net = res.column("net_displacement_cm")
    plots.plot_sweep(vals, net, res.success, args.param, ax=ax,
                     unit=f"[{unit}]" if unit else "")
    if np.isfinite(net).any():
        i = int(np.nanargmax(net))
        ax.plot([vals[i]], [net[i]], "*", color="C3", ms=14,
                label=f"maximum {net[i]:.3f} cm at {vals[i]:g}")
        ax.legend(fontsize=8)
    ax2.plot(vals, res.column("torque_cost_N2cm2"), "-o", ms=4, color="C2")
    ax2.set_xlabel(f"{args.param} [{unit}]" if unit else args.param)
    ax2.set_ylabel("torque cost ⟨T²⟩ over the run [N²·cm²]")
    ax2.grid(alpha=0.3)
    fig.suptitle(f"{problem.name}: {problem.simulation.cycles} cycles, "
                 f"{problem.simulation.steps_per_cycle} steps/cycle", fontsize=9)
    fig.tight_layout()
    summary = {"kind": "sweep", "problem": problem.name, "param": args.param,
               "values": list(values), "workers": res.workers, "wall_time_s": res.wall_time_s,
               "success": bool(res.success.all()), "points": list(res.rows),
               "provenance": results.provenance()}
    out = _out_dir(args, problem, "sweep")
    files = {"problem.yaml": results.bundle_yaml(problem),
             "sweep.json": results.to_json(summary),
             "sweep.csv": results.to_csv(header, csv_rows)}
    if not args.no_plot:
        files["sweep.png"] = results.figure_png(fig)
    results.write_bundle(out, files)
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"{args.param} [{unit}]   net displacement [cm]   <T^2> [N^2·cm^2]   status")
        for r in res.rows:
            print(f"{str(r['value']):>12}   {r['net_displacement_cm'] or float('nan'):>12.4f}"
                  f"   {r['torque_cost_N2cm2'] or float('nan'):>12.6g}   "
                  f"{'ok' if r['success'] else 'FAILED: ' + r['message']}")
        print(f"{len(values)} runs on {res.workers} workers in {res.wall_time_s:.1f} s; "
              f"written to {out}/")
    return 0 if res.success.all() else 3


def _load(args, extra=(), require_free: bool = False):
    """(Problem, SolveOptions) from the problem file, ``--set`` (``codesign.*`` items go to the
    options), ``extra`` option overrides and ``--free`` fields."""
    from .nlp import load_options
    from .results import _check_target, check_writable
    if getattr(args, "out", None):            # refuse a bad --out before computing anything
        _check_target(Path(args.out))
    physical, solver = split_overrides(args.overrides)
    problem = load_problem(args.problem, physical)
    if not getattr(args, "out", None):
        check_writable(Path("results") / problem.name / args.command, "results folder")
    solver = solver + list(extra)
    if getattr(args, "free", None):
        solver.append("codesign.free=[" + ", ".join(args.free) + "]")
    options = load_options(args.problem, solver)
    args._options = options
    if require_free and not options.free:
        raise ProblemError("codesign.free: nothing to choose; pass --free design.k_minus (or set "
                           "codesign.free in the problem file)")
    return problem, options


def _free_overrides(args) -> list[str]:
    extra = []
    if args.objective:
        extra.append(f"codesign.objective={args.objective}")
    if args.budget is not None:
        extra.append(f"codesign.torque_budget_N2cm2={args.budget!r}")
    if args.min_displacement is not None:
        extra.append(f"codesign.min_displacement_cm={args.min_displacement!r}")
    if args.multistart is not None:
        extra.append(f"codesign.multistart={args.multistart}")
    return extra


def cmd_solve(args) -> int:
    from . import results
    from .nlp import WarmStart, solve
    problem, options = _load(args, _free_overrides(args), require_free=True)
    warm = WarmStart.load(args.warm_start) if args.warm_start else None

    def progress(msg):
        print(f"[solve] {msg}", file=sys.stderr, flush=True)
    with _executor(args) as ex:
        sol = solve(problem, options, warm_start=warm, progress=progress, executor=ex)
    out = _out_dir(args, problem, "solve")
    sol.save(out, plot=not args.no_plot, animate=args.animate)
    summary = sol.summary()
    if args.json:
        print(results.to_json(summary), end="")
    else:
        state = ("optimal and verified" if sol.success else "NOT an optimum" if sol.status not in
                 ("Solve_Succeeded",) else "converged, NOT verified")
        print(f"{problem.name}: {sol.status}; {state}")
        print(f"  {sol.message}")
        for k, v in sol.design.items():
            print(f"  {k:>14} = {v:10.4f}")
        print(f"  displacement per cycle {sol.cycle_displacement_cm:.5f} cm, "
              f"<T^2> {sol.torque_cost_N2cm2:.6g} N^2·cm^2")
        print(f"  iterations {sol.iterations}, wall time {sol.wall_time_s:.1f} s; "
              f"written to {out}/")
    return 0 if sol.success else 3


def cmd_inspect(args) -> int:
    from . import inspect, results
    problem, options = _load(args)
    if args.export:
        results._check_target(Path(args.export), "--export")
    funcs = inspect.model_functions(problem)
    tables = [inspect.function_table(f) for f in funcs.values()]
    report = {"problem": problem.name, "functions": tables}
    files = {"problem.yaml": results.bundle_yaml(problem, options)}
    if options.free:
        nlp, jac, hess = inspect.nlp_structure(problem, options)
        report["nlp"] = nlp
        files["sparsity.png"] = results.figure_png(inspect.spy_figure(
            jac, hess, f"{problem.name}: joint cycle NLP, free {', '.join(nlp['free'])}",
            nlp["blocks"]))
    out = _out_dir(args, problem, "inspect")
    files["inspect.json"] = results.to_json(report)
    results.write_bundle(out, files)
    if args.export:
        inspect.export(funcs, args.export)
    if args.json:
        print(results.to_json(report), end="")
        return 0
    for t in tables:
        ins = ", ".join(f"{i['name']}[{i['shape'][0]}x{i['shape'][1]}]" for i in t["inputs"])
        outs = ", ".join(f"{o['name']}[{o['shape'][0]}x{o['shape'][1]}]" for o in t["outputs"])
        print(f"{t['name']:>15}({ins}) -> ({outs})")
    if "nlp" in report:
        n = report["nlp"]
        print(f"joint NLP on {n['steps_per_cycle']} steps/cycle, free {n['free']}: "
              f"{n['variables']} variables, {n['constraints']} constraints")
        print(f"  constraint Jacobian {n['jacobian']['shape']}: {n['jacobian']['nnz']} non-zeros; "
              f"Lagrangian Hessian {n['hessian']['shape']}: {n['hessian']['nnz']} non-zeros "
              f"({n['hessian']['stored']})")
    else:
        print("(no free design variables: pass --free to see the NLP's size and sparsity)")
    print(f"written to {out}/" + (f"; functions exported to {args.export}/" if args.export else ""))
    return 0


MAX_POINTS = 200


def _check_points(n: int) -> None:
    if not 2 <= n <= MAX_POINTS:
        raise ProblemError(f"--points: must be an integer in [2, {MAX_POINTS}], got {n}")


def cmd_pareto(args) -> int:
    from . import results
    from .pareto import pareto_front
    problem, options = _load(args, require_free=True)
    _check_points(args.points)
    with _executor(args) as ex:
        front = pareto_front(problem, options, args.points, warm=not args.cold, executor=ex,
                             progress=lambda m: print(f"[pareto] {m}", file=sys.stderr,
                                                      flush=True))
    out = _out_dir(args, problem, "pareto")
    front.save(out, plot=not args.no_plot)
    summary = front.summary()
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"{'kind':>16} {'Δx [cm]':>9} {'<T^2> [N^2·cm^2]':>17}  status")
        for p in front.points:
            flag = "" if (p.success and p.verified) else "  <- NOT a verified optimum"
            print(f"{p.kind:>16} {p.cycle_displacement_cm:9.4f} {p.torque_cost_N2cm2:17.6g}  "
                  f"{p.status}{' (dominated)' if not p.non_dominated and p.verified else ''}"
                  f"{flag}")
        print(f"{len(front.points)} points, {front.iterations} IPOPT iterations, "
              f"{front.wall_time_s:.1f} s; written to {out}/")
    ok = all(p.success and p.verified for p in front.points)
    return 0 if ok else 3


def cmd_fronts(args) -> int:
    from . import results
    from .fronts import all_fronts, families_figure
    from .pareto import front_rows
    problem, options = _load(args)
    _check_points(args.points)
    if args.quick:
        options = options.replace(multistart=0)
    thetas = np.linspace(0, -90, 7 if args.quick else 19)
    with _executor(args) as ex:
        fam = all_fronts(problem, options, points=4 if args.quick else args.points,
                         thetas=thetas, executor=ex,
                         progress=lambda m: print(f"[fronts] {m}", file=sys.stderr, flush=True))
    summary = {"problem": problem.name, "reference_cycle_displacement_cm": fam.reference_cm,
               "reference_torque_cost_N2cm2": fam.reference_N2cm2,
               "fronts": {k: [p.row() for p in f.points] for k, f in fam.fronts.items()},
               "hard_stop": [dataclasses.asdict(p) for p in fam.hard_stop],
               "fully_actuated": [p.row() for p in fam.actuated],
               "fraction_of_fully_actuated": None if fam.fraction is None else {
                   **dataclasses.asdict(fam.fraction), "sentence": fam.fraction.sentence()},
               "wall_time_s": fam.wall_time_s, "provenance": results.provenance()}
    # one column per design value (the families free different ones; empty where not free)
    per_family = {k: front_rows(f) for k, f in fam.fronts.items()}
    names = []
    for h, _ in per_family.values():
        names += [n for n in h[11:] if n not in names]
    header = ["family", "budget_N2cm2", "cycle_displacement_cm", "torque_cost_N2cm2", "status",
              "verified", "non_dominated", "kind", "theta_low_deg"] + names
    rows = []
    for k, (h, rs) in per_family.items():
        for r in rs:
            vals = dict(zip(h[11:], r[11:]))
            rows.append([k, r[1], r[2], r[3], r[4], r[5], r[6], r[0], ""] +
                        [vals.get(n, "") for n in names])
    rows += [["hard stop", float("nan"), p.cycle_displacement_cm, p.torque_cost_N2cm2,
              "ok" if p.success and p.converged else p.message, p.success and p.converged,
              "", "simulation", p.theta_low_deg] + [""] * len(names) for p in fam.hard_stop]
    rows += [["fully actuated", p.budget_N2cm2 if p.budget_N2cm2 is not None else float("nan"),
              p.cycle_displacement_cm, p.torque_cost_N2cm2, p.status, p.verified, "",
              "max_displacement" if p.budget_N2cm2 is None else "budget", ""]
             + [""] * len(names) for p in fam.actuated]
    out = _out_dir(args, problem, "fronts")
    files = {"problem.yaml": results.bundle_yaml(problem, options),
             "fronts.json": results.to_json(summary), "fronts.csv": results.to_csv(header, rows)}
    if not args.no_plot:
        files["fronts.png"] = results.figure_png(families_figure(fam))
    results.write_bundle(out, files)
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"written to {out}/ in {fam.wall_time_s:.1f} s")
    return 0


def _reevaluate(args):
    """Limit-cycle (Δx, ⟨T²⟩) of one design (a picklable task)."""
    from .simulate import limit_cycle
    problem, overrides, N = args
    lc = limit_cycle(problem.replace(**overrides), steps_per_cycle=N)
    return lc.cycle_displacement_cm, lc.torque_cost_N2cm2, lc.converged


def cmd_baseline_nsga2(args, problem, options) -> int:
    from . import results
    from .baselines import hypervolume, nsga2_baseline
    from .executor import local_executor
    from .nlp.design import DesignSpace
    with _executor(args) as given:
        res = nsga2_baseline(problem, options.free, generations=args.generations,
                             population=args.population, seed=args.seed, workers=args.workers,
                             executor=given, progress=lambda m: print(f"[nsga2] {m}",
                                                                      file=sys.stderr, flush=True))
        space = DesignSpace.from_problem(problem, options)
        tasks = [(problem, space.overrides(d), options.steps_per_cycle) for d in res.d]
        with local_executor(given, args.workers, tasks=len(tasks)) as ex:
            lcs = list(ex.map(_reevaluate, tasks))
    rows = [{"design": des, "third_cycle_displacement_cm": float(a),
             "third_cycle_torque_cost_N2cm2": float(b), "cycle_displacement_cm": lc[0],
             "torque_cost_N2cm2": lc[1], "limit_cycle_converged": lc[2]}
            for des, a, b, lc in zip(res.designs, res.third_cycle_displacement_cm,
                                     res.third_cycle_torque_cost_N2cm2, lcs)]
    hv = hypervolume([r["cycle_displacement_cm"] for r in rows],
                     [r["torque_cost_N2cm2"] for r in rows])
    summary = {"kind": "baseline", "problem": problem.name, "method": "pymoo NSGA-II",
               "front": rows, "hypervolume_limit_cycle": hv,
               "hypervolume_reference": {"cycle_displacement_cm": 0.0,
                                         "torque_cost_N2cm2": 20000.0},
               "nfev": res.nfev, "generations": res.generations, "population": res.population,
               "seed": args.seed, "wall_time_s": res.wall_time_s,
               "provenance": results.provenance()}
    out = _out_dir(args, problem, "baseline_nsga2")
    names = list(space.names)
    csv_rows = [[r["third_cycle_displacement_cm"], r["third_cycle_torque_cost_N2cm2"],
                 r["cycle_displacement_cm"], r["torque_cost_N2cm2"], r["limit_cycle_converged"]]
                + [r["design"][n] for n in names] for r in rows]
    results.write_bundle(out, {
        "problem.yaml": results.bundle_yaml(problem, options),
        "baseline.json": results.to_json(summary),
        "front.csv": results.to_csv(["third_cycle_displacement_cm",
                                     "third_cycle_torque_cost_N2cm2", "cycle_displacement_cm",
                                     "torque_cost_N2cm2", "limit_cycle_converged"] + names,
                                    csv_rows)})
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"NSGA-II: {len(rows)} non-dominated designs after {res.nfev} simulations "
              f"({res.wall_time_s:.1f} s); limit-cycle hypervolume {hv:.6g} cm·N²·cm² "
              f"(reference Δx = 0, <T^2> = 20000); written to {out}/")
    return 0


def cmd_baseline(args) -> int:
    from . import results
    from .baselines import evolutionary_baseline
    from .simulate import limit_cycle
    problem, options = _load(args, require_free=True)
    if args.generations < 1:
        raise ProblemError(f"--generations: must be an integer >= 1, got {args.generations}")
    if args.population is not None and args.population < 4:
        raise ProblemError(f"--population: must be an integer >= 4, got {args.population}")
    if args.seed < 0:
        raise ProblemError(f"--seed: must be an integer >= 0, got {args.seed}")
    if args.workers is not None and args.workers < 1:
        raise ProblemError(f"--workers: must be an integer >= 1, got {args.workers}")
    if args.method == "nsga2":
        return cmd_baseline_nsga2(args, problem, options)
    with _executor(args) as ex:
        res = evolutionary_baseline(problem, options.free, generations=args.generations,
                                    population=args.population, seed=args.seed,
                                    workers=args.workers, executor=ex,
                                    progress=lambda m: print(f"[baseline] {m}",
                                                             file=sys.stderr, flush=True))
    from .nlp.design import DesignSpace
    best = problem.replace(**DesignSpace.from_problem(problem, options).overrides(res.d))
    lc = limit_cycle(best, steps_per_cycle=problem.simulation.steps_per_cycle)
    summary = {"problem": problem.name, "method": "scipy differential_evolution",
               "design": res.design, "third_cycle_displacement_cm": res.third_cycle_displacement_cm,
               "limit_cycle_displacement_cm": lc.cycle_displacement_cm,
               "limit_cycle_converged": lc.converged, "nfev": res.nfev,
               "generations": res.generations, "population": res.population, "seed": args.seed,
               "wall_time_s": res.wall_time_s, "message": res.message,
               "provenance": results.provenance()}
    out = _out_dir(args, problem, "baseline")
    # IPOPT from DE's best design (one start): the local optimum next to what DE found
    from .nlp import solve
    print("[baseline] IPOPT from the best design found (one start)", file=sys.stderr,
          flush=True)
    polish = solve(best, options.replace(multistart=0))
    summary["ipopt_from_best"] = {"status": polish.status, "success": polish.success,
                                  "verified": polish.verified, "design": polish.design,
                                  "cycle_displacement_cm": polish.cycle_displacement_cm}
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator
    fig, ax = plt.subplots(figsize=(7, 4.2))
    g = [h[0] for h in res.history]
    ax.plot(g, [h[1] for h in res.history], "-", color="C3",
            label="DE: best third-cycle Δx (its fitness)")
    ax.axhline(lc.cycle_displacement_cm, color="C3", ls=":",
               label=f"DE's best design on the limit cycle: {lc.cycle_displacement_cm:.3f} cm")
    ax.axhline(polish.cycle_displacement_cm, color="C0", ls="--",
               label=f"IPOPT from DE's best (limit cycle): {polish.cycle_displacement_cm:.3f} cm"
                     f"{'' if polish.success else ' — NOT verified: ' + polish.status}")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("generation")
    ax.set_ylabel("displacement [cm per cycle]")
    ax.set_title(f"differential evolution, population {res.population}, seed {args.seed}",
                 fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    files = {"problem.yaml": results.bundle_yaml(problem, options),
             "baseline.json": results.to_json(summary),
             "history.csv": results.to_csv(["generation", "best_third_cycle_displacement_cm",
                                            "wall_time_s"], res.history)}
    if not args.no_plot:
        files["history.png"] = results.figure_png(fig)
    else:
        import matplotlib.pyplot as plt
        plt.close(fig)
    results.write_bundle(out, files)
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"best third-cycle displacement {res.third_cycle_displacement_cm:.4f} cm after "
              f"{res.nfev} simulations ({res.wall_time_s:.1f} s); limit cycle "
              f"{lc.cycle_displacement_cm:.4f} cm/cycle")
        for k, v in res.design.items():
            print(f"  {k:>14} = {v:10.4f}")
        print(f"IPOPT from that design (one start): {polish.cycle_displacement_cm:.4f} cm/cycle "
              f"({polish.status}, verified = {polish.verified})")
        print(f"written to {out}/")
    return 0


def cmd_atlas(args) -> int:
    from . import results
    from .atlas import (PAPER_DESIGNS, atlas, atlas_figure, grid_problems, inputs_yaml,
                        parse_axis)
    extra = [f"codesign.multistart={args.multistart}"] if args.multistart is not None else []
    problem, options = _load(args, extra, require_free=True)
    if not args.grid:
        raise ProblemError("--grid: at least one axis, e.g. --grid body.drag_N=0:22:12 "
                           "--grid medium.depth_scale=0.25:2:8")
    axes = tuple(parse_axis(g) for g in args.grid)
    grid_problems(problem, axes)              # every grid point valid before any work
    fixed = {} if args.no_fixed else dict(PAPER_DESIGNS)
    args.grid_axes = [{"field": a.field, "values": list(a.values)} for a in axes]
    out = _out_dir(args, problem, "atlas")
    inputs = inputs_yaml(problem, options, axes, fixed)
    if (out / "atlas.yaml").is_file():
        if (out / "atlas.yaml").read_text() != inputs:
            raise ProblemError(f"--out {out}: holds an atlas of other inputs (its atlas.yaml "
                               f"differs); choose another folder")
    else:
        results._check_target(out)
        results.write_files(out, {results.MARKER: "one codesign atlas (points/ fill in as they "
                                                  "finish)\n", "atlas.yaml": inputs})

    def say(msg):
        print(f"[atlas] {msg}", file=sys.stderr, flush=True)
    with _executor(args) as ex:
        res = atlas(problem, options, axes, fixed=fixed, executor=ex, folder=out, progress=say)
    header, rows = res.table()
    summary = res.summary()
    files = {"atlas.csv": results.to_csv(header, rows), "atlas.json": results.to_json(summary),
             "problem.yaml": results.bundle_yaml(problem, options)}
    if not args.no_plot:
        files["atlas.png"] = results.figure_png(atlas_figure(res))
    results.write_files(out, files)
    bad = summary["failed_or_unverified"]
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"{len(res.rows)} points ({res.computed} solved by this run, the rest stored), "
              f"{len(bad)} failed or unverified, {res.wall_time_s:.1f} s; written to {out}/")
    return 0 if not bad else 3


def _study_all(args) -> int:
    """Every study, then REPORT.md beside their folders (``report``: only reassemble)."""
    import contextlib
    import io

    from . import report
    from .studies import STUDIES
    base = Path(args.out) if args.out else Path("results")
    if args.name == "all":
        for name in STUDIES:
            print(f"[study] {name}", file=sys.stderr, flush=True)
            sub = argparse.Namespace(**{**vars(args), "name": name,
                                        "out": str(base / report.STUDIES_DIR / name),
                                        "json": False})
            with contextlib.redirect_stdout(io.StringIO()):
                cmd_study(sub)
    print(f"written to {report.write(base)}")
    return 0


def cmd_study(args) -> int:
    from . import results
    from .studies import STUDIES, run_study
    if args.name in ("all", "report"):
        return _study_all(args)
    if args.name not in STUDIES:
        raise ProblemError(f"study: must be one of {', '.join(STUDIES)} or all, "
                           f"got {args.name!r}")
    from .executor import use
    problem = _load(args)[0]
    with _executor(args) as ex, use(ex):
        out = run_study(args.name, problem, quick=args.quick)
    summary = {"study": out.name, "quick": args.quick, "problem": problem.name,
               "checks": out.checks, **out.summary, "provenance": results.provenance()}
    d = Path(args.out) if args.out else Path("results") / "studies" / args.name
    results.write_bundle(d, {**out.files, "summary.md": out.markdown,
                             "summary.json": results.to_json(summary),
                             "problem.yaml": results.bundle_yaml(problem)})
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(out.markdown)
        print(f"written to {d}/")
    return 0


COMMANDS = {"study": cmd_study, "simulate": cmd_simulate, "sweep": cmd_sweep, "solve": cmd_solve,
            "inspect": cmd_inspect, "pareto": cmd_pareto, "fronts": cmd_fronts,
            "baseline": cmd_baseline, "atlas": cmd_atlas}


def main(argv=None) -> int:
    from . import interrupt
    args = build_parser().parse_args(argv)
    if argv is None:                          # the console command: Ctrl-C stops IPOPT too
        interrupt.install()
    try:
        rc = COMMANDS[args.command](args)
        if getattr(args, "_latest", None) and (Path(*args._latest)).is_dir():
            from .results import point_latest
            point_latest(*args._latest)
        return rc
    except KeyboardInterrupt:
        print(f"codesign: interrupted: {args.command} stopped; nothing was written",
              file=sys.stderr)
        return 130
    except ProblemError as exc:
        print(f"codesign: error: {exc}", file=sys.stderr)
        return 2
    except (np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError) as exc:
        # a numerical failure is the computation's, not the input's: status failed, exit 3
        print(f"codesign: failed: numerical failure in {args.command} "
              f"({type(exc).__name__}: {exc}); nothing was written", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
