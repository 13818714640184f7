"""Command line: parse → load problem → library call → write results/. Thin by design.

Exit codes: 0 success; 2 bad input (nothing written); 3 the computation ran but did not succeed
(its summary, marked ``success: false``, is written).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .problem import ProblemError, load_problem, unit_of


def _add_problem_args(p: argparse.ArgumentParser):
    p.add_argument("problem", help="problem YAML file (e.g. problems/reference.yaml)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="dotted.key=VALUE", help="override a field (YAML-parsed value)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", default=None, help="output folder (default results/<name>/<command>)")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="codesign", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="forward-simulate a design (implicit Euler)")
    _add_problem_args(s)
    s.add_argument("--halving", action="store_true",
                   help="also run with half the step and report the change of the figures")
    w = sub.add_parser("sweep", help="one-parameter sweep of the simulator, over all cores")
    _add_problem_args(w)
    w.add_argument("--param", required=True, help="dotted field to sweep, e.g. design.k_minus")
    w.add_argument("--values", required=True, help="start:stop:step, a comma list or [a, b]")
    w.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    return ap


def _out_dir(args, problem, command: str) -> Path:
    return Path(args.out) if args.out else Path("results") / problem.name / command


def cmd_simulate(args) -> int:
    from . import plots, results
    from .simulate import _stepper, simulate
    problem = load_problem(args.problem, args.overrides)
    res = simulate(problem, halving=args.halving)
    summary = {"problem": problem.name, **res.summary(), "versions": results.versions()}
    tr = res.trajectory
    header = ["t_s", "x_cm", "phi1_rad"] + [f"q{i + 2}_rad" for i in range(tr.q.shape[1])] + [
        "torque_Ncm"]
    rows = ([float(tr.t[k]), float(tr.x[k]), float(tr.phi1[k]), *map(float, tr.q[k]),
             float(tr.torque[k])] for k in range(len(tr.t)))
    fig = plots.simulation_figure(res, _stepper(problem).model, title=problem.name)
    out = _out_dir(args, problem, "simulate")
    results.write_bundle(out, {
        "problem.yaml": results.problem_yaml(problem),
        "summary.json": results.to_json(summary),
        "trajectory.csv": results.to_csv(header, rows),
        "simulate.png": results.figure_png(fig),
    })
    if args.json:
        print(results.to_json(summary), end="")
    else:
        print(f"{problem.name}: {'converged' if res.success else 'FAILED'} — {res.message}")
        if res.success:
            cyc = ", ".join(f"{d:.4f}" for d in res.cycle_displacement_cm)
            print(f"  net displacement over {res.cycles} cycles: {res.net_displacement_cm:.4f} cm")
            print(f"  per cycle [cm]: {cyc}")
            print(f"  torque cost <T^2>: {res.torque_cost_N2cm2:.6g} N^2·cm^2")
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
    problem = load_problem(args.problem, args.overrides)
    values = parse_values(args.values)
    res = sweep(problem, args.param, values, workers=args.workers)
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
    fig, ax = plt.subplots(figsize=(6, 4))
    vals = [v if isinstance(v, (int, float)) else float("nan") for v in values]
    plots.plot_sweep(vals, res.column("net_displacement_cm"), res.success, args.param, ax=ax,
                     unit=f"[{unit}]" if unit else "")
    ax.set_title(f"{problem.name}: {problem.simulation.cycles} cycles, "
                 f"{problem.simulation.steps_per_cycle} steps/cycle", fontsize=9)
    summary = {"problem": problem.name, "param": args.param, "values": list(values),
               "workers": res.workers, "wall_time_s": res.wall_time_s,
               "success": bool(res.success.all()), "points": list(res.rows),
               "versions": results.versions()}
    out = _out_dir(args, problem, "sweep")
    results.write_bundle(out, {
        "problem.yaml": results.problem_yaml(problem),
        "sweep.json": results.to_json(summary),
        "sweep.csv": results.to_csv(header, csv_rows),
        "sweep.png": results.figure_png(fig),
    })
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


COMMANDS = {"simulate": cmd_simulate, "sweep": cmd_sweep}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except ProblemError as exc:
        print(f"codesign: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
