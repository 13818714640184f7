"""One-parameter sweeps of the forward simulator (the paper's Fig. 3 style), over all cores.

Each value of the swept field is a separate, independently validated problem
(``Problem.replace``); the runs go to a process pool (one worker per core) and a progress bar on
stderr counts them as they finish. A failed simulation stays in the table with ``success = False``
and its message; it is never dropped.
"""
from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np
import yaml

from .problem import Problem, ProblemError


@dataclass(frozen=True)
class SweepResult:
    param: str
    values: tuple
    rows: tuple          # one dict per value (simulation summary + the value)
    wall_time_s: float
    workers: int

    def column(self, name):
        return np.array([r[name] if r[name] is not None else np.nan for r in self.rows], float)

    @property
    def success(self):
        return np.array([r["success"] for r in self.rows], bool)


def parse_values(spec: str) -> list:
    """Comma-separated items, each a number or ``start:stop:step`` (stop included), or a YAML
    list: ``"10,50:500:50"`` → 10, 50, 100, …, 500."""
    spec = spec.strip()
    bad = ProblemError(f"--values: must be comma-separated numbers or start:stop:step ranges "
                       f"(step > 0, stop >= start), or a YAML list, got {spec!r}")
    if spec.startswith("["):
        try:
            vals = yaml.safe_load(spec)
        except yaml.YAMLError:
            raise bad from None
        if not isinstance(vals, list) or not vals:
            raise bad
        return vals
    vals = []
    for item in spec.split(","):
        try:
            parts = [float(s) for s in item.split(":")]
        except ValueError:
            raise bad from None
        if len(parts) == 1:
            vals.append(parts[0])
        elif len(parts) == 3 and parts[2] > 0 and parts[1] >= parts[0]:
            start, stop, step = parts
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            vals.extend(start + i * step for i in range(n))
        else:
            raise bad
    return [int(v) if float(v).is_integer() else v for v in vals]


def _run_one(problem: Problem, param: str, value):
    from .simulate import simulate
    res = simulate(problem.replace(**{param: value}))
    row = {"value": value, **res.summary()}
    return row


def _simulate_summary(problem: Problem, cycles=None):
    from .simulate import simulate
    res = simulate(problem, cycles=cycles)
    out = res.summary()
    out["x_t"] = [res.trajectory.t.tolist(), res.trajectory.x.tolist()] if res.success else None
    return out


def run_many(problems, label: str = "simulations", workers: int | None = None,
             progress: bool = True, cycles=None) -> list[dict]:
    """Simulate each problem (in parallel over the cores); summaries in the input order, each
    with the body trajectory under ``x_t`` = [t, x]."""
    problems = list(problems)
    workers = max(1, min(workers or os.cpu_count() or 1, len(problems)))
    bar = Progress(len(problems), label) if progress else None
    rows = [None] * len(problems)
    if workers == 1:
        for i, pr in enumerate(problems):
            rows[i] = _simulate_summary(pr, cycles)
            bar and bar.advance()
        return rows
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(_simulate_summary, pr, cycles): i for i, pr in enumerate(problems)}
        for fut in as_completed(futs):
            rows[futs[fut]] = fut.result()
            bar and bar.advance()
    return rows


class Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total: int, label: str, stream=None):
        self.total, self.label, self.done = total, label, 0
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self._draw()

    def advance(self, note: str = ""):
        self.done += 1
        self._draw(note)

    def _draw(self, note: str = ""):
        w = 30
        fill = int(w * self.done / max(self.total, 1))
        el = time.perf_counter() - self.t0
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (w - fill)}] "
                          f"{self.done}/{self.total} {el:5.1f} s {note:<30}")
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def sweep(problem: Problem, param: str, values, workers: int | None = None,
          progress: bool = True) -> SweepResult:
    """Simulate ``problem`` with ``param`` set to each of ``values`` (validated before any run)."""
    for v in values:                          # bad values fail here, before anything runs
        problem.replace(**{param: v})
    workers = max(1, min(workers or os.cpu_count() or 1, len(values)))
    t0 = time.perf_counter()
    bar = Progress(len(values), f"sweep {param}") if progress else None
    rows = [None] * len(values)
    if workers == 1:
        for i, v in enumerate(values):
            rows[i] = _run_one(problem, param, v)
            bar and bar.advance(f"{param}={v}")
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(_run_one, problem, param, v): i for i, v in enumerate(values)}
            for fut in as_completed(futs):
                i = futs[fut]
                rows[i] = fut.result()
                bar and bar.advance(f"{param}={values[i]}")
    return SweepResult(param, tuple(values), tuple(rows), time.perf_counter() - t0, workers)
