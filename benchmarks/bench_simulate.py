"""Benchmark: the project's simulator against a plain per-step rootfinder loop.

Both integrate the reference problem (k+ = 700, k− = 100) over 10 cycles × 400 steps with
implicit Euler, on the same CasADi model functions and the same per-step predictor (previous
velocity × ratio of stroke rates). The baseline is a Python loop calling CasADi's Newton
rootfinder once per step; the project's simulator runs blocks of steps as one compiled call.

    python benchmarks/bench_simulate.py [--repeats 5]

Prints the median wall time of each, their ratio, and the figures both computed. Then, as whole
processes (what a script calling the command pays: interpreter start, imports, the run, the
files): ``codesign simulate --json --no-plot`` against ``python bench_simulate.py --loop-only``
(the same loop in a process of its own), median of the repeats; goal ≤ 0.5.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from codesign.model import params_from_problem, stroke_grid
from codesign.problem import load_problem
from codesign.simulate import simulate, stepper

ROOT = Path(__file__).resolve().parents[1]


def baseline(problem, model, p, N=400, C=10, tol=None):
    tol = tol or problem.simulation.newton_tol
    rf = ca.rootfinder("rf", "newton", model.step_residual,
                       {"abstol": tol * 0.1, "max_iter": 50, "error_on_fail": False})
    t, phi = stroke_grid(problem, N, C)
    h = t[1] - t[0]
    rates = np.diff(phi) / h
    y, v = np.zeros(model.ny), np.zeros(model.ny)
    xs, T2, bad = [0.0], [], 0
    for k in range(len(t) - 1):
        g = v * (rates[k] / rates[k - 1] if k else 1.0)
        v = np.asarray(rf(g, y, phi[k], phi[k + 1], h, p)).ravel()
        r = np.max(np.abs(np.asarray(model.step_residual(v, y, phi[k], phi[k + 1], h, p))))
        bad += not (r <= tol)
        y = y + h * v
        T2.append(float(model.torque(y, v, phi[k + 1], rates[k], p)) ** 2)
        xs.append(y[0])
    return y[0], float(np.mean(T2)), bad


OVERRIDES = ["design.k_plus=700", "design.k_minus=100", "simulation.cycles=10",
             "simulation.steps_per_cycle=400"]


def _process(argv) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, cwd=ROOT)
    return time.perf_counter() - t0


def whole_processes(repeats: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        cli = [sys.executable, "-m", "codesign", "simulate", "problems/reference.yaml", "--json",
               "--no-plot", "--out", f"{tmp}/run"] + sum((["--set", o] for o in OVERRIDES), [])
        loop = [sys.executable, str(Path(__file__).resolve()), "--loop-only"]
        _process(cli)                          # compile cache warm
        tc = statistics.median(_process(cli) for _ in range(repeats))
        tl = statistics.median(_process(loop) for _ in range(repeats))
    print(f"whole process, median of {repeats}: `codesign simulate --json --no-plot` {tc:.3f} s, "
          f"plain rootfinder loop {tl:.3f} s: ratio {tc / tl:.2f} (goal <= 0.5)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--loop-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    problem = load_problem(ROOT / "problems" / "reference.yaml", OVERRIDES)
    if args.loop_only:
        st = stepper(problem)
        baseline(problem, st.model, params_from_problem(problem))
        return
    t0 = time.perf_counter()
    st = stepper(problem)
    build = time.perf_counter() - t0
    p = params_from_problem(problem)
    ours, base = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        res = simulate(problem)
        ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        bx, bT2, bad = baseline(problem, st.model, p)
        base.append(time.perf_counter() - t0)
    to, tb = statistics.median(ours), statistics.median(base)
    print("reference problem, k+ = 700, k- = 100 N·cm/rad, 10 cycles x 400 steps (4000 steps)")
    print(f"model build + compile (once per process, cached on disk): {build:8.3f} s")
    print(f"codesign simulate (compiled blocks), median of {args.repeats}: {to:8.4f} s")
    print(f"plain loop, one rootfinder call per step, median of {args.repeats}: {tb:8.4f} s")
    print(f"speed-up: {tb / to:6.1f}x")
    print(f"net displacement [cm]:  codesign {res.net_displacement_cm:.12f}   loop {bx:.12f}   "
          f"rel. diff {abs(res.net_displacement_cm - bx) / abs(bx):.1e}")
    print(f"<T^2> [N^2·cm^2]:       codesign {res.torque_cost_N2cm2:.9f}   loop {bT2:.9f}   "
          f"rel. diff {abs(res.torque_cost_N2cm2 - bT2) / bT2:.1e}")
    print(f"steps above tolerance: codesign {res.unrecovered_steps} "
          f"(recovered {len(res.recovered_steps)}), loop {bad}")
    whole_processes(args.repeats)


if __name__ == "__main__":
    main()
