"""One-parameter sweeps of the forward simulator (the paper's Fig. 3 style), over all cores.

Each value of the swept field is a separate, independently validated problem
(``Problem.replace``); the runs go to an executor (default: local processes, one per core; see
:mod:`codesign.executor`) and a progress bar on stderr counts them as they come back. A failed simulation stays in the table with ``success = False``
and its message; it is never dropped.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
import yaml

from .validate import load_yaml

from .executor import executor_workers, local_executor
from .problem import Problem, ProblemError
from .resources import MAX_SWEEP_VALUES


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
            vals = load_yaml(spec)
        except yaml.YAMLError:
            raise bad from None
        if not isinstance(vals, list) or not vals:
            raise bad
        if len(vals) > MAX_SWEEP_VALUES:
            raise ProblemError(f"--values: at most {MAX_SWEEP_VALUES} values, got {len(vals)}")
        return vals
    vals = []
    items = spec.split(",")
    if len(items) > MAX_SWEEP_VALUES:
        raise ProblemError(f"--values: at most {MAX_SWEEP_VALUES} values, got {len(items)}")
    for item in items:
        try:
            parts = [float(s) for s in item.split(":")]
        except ValueError:
            raise bad from None
        if len(parts) == 1:
            vals.append(parts[0])
        elif len(parts) == 3 and parts[2] > 0 and parts[1] >= parts[0]:
            start, stop, step = parts
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            if len(vals) + n > MAX_SWEEP_VALUES:
                raise ProblemError(f"--values: at most {MAX_SWEEP_VALUES} values, got "
                                   f"{len(vals) + n} from {item!r}")
            vals.extend(start + i * step for i in range(n))
        else:
            raise bad
    return [int(v) if float(v).is_integer() else v for v in vals]


def _run_one(args):
    from .simulate import simulate
    problem, param, value = args
    res = simulate(problem.replace(**{param: value}))
    return {"value": value, **res.summary()}


def _simulate_summary(args):
    from .simulate import simulate
    problem, cycles = args
    res = simulate(problem, cycles=cycles)
    out = res.summary()
    out["x_t"] = [res.trajectory.t.tolist(), res.trajectory.x.tolist()] if res.success else None
    return out


def _map(fn, tasks, label, notes, executor, workers, progress) -> list:
    """fn over tasks on the executor, in input order, with a progress bar."""
    bar = Progress(len(tasks), label) if progress else None
    rows = []
    with local_executor(executor, workers, tasks=len(tasks)) as ex:
        for note, row in zip(notes, ex.map(fn, tasks)):
            rows.append(row)
            bar and bar.advance(note)
    return rows


def run_many(problems, label: str = "simulations", workers: int | None = None,
             progress: bool = True, cycles=None, executor=None) -> list[dict]:
    """Simulate each problem (default: in parallel over the cores); summaries in the input
    order, each with the body trajectory under ``x_t`` = [t, x]."""
    tasks = [(pr, cycles) for pr in problems]
    return _map(_simulate_summary, tasks, label, [""] * len(tasks), executor, workers, progress)


class Progress:
    """Progress on stderr: a one-line bar redrawn in place on a terminal; on anything else (a
    log file, a pipe) plain lines, one per 10 % of the work and one at the end, with no ``\r``."""

    def __init__(self, total: int, label: str, stream=None):
        self.total, self.label, self.done = total, label, 0
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self._next = 0
        self._draw()

    def advance(self, note: str = ""):
        self.done += 1
        self._draw(note)

    def _draw(self, note: str = ""):
        el = time.perf_counter() - self.t0
        if not self.tty:
            if self.done >= self._next or self.done == self.total:
                self.stream.write(f"{self.label}: {self.done}/{self.total} done, {el:.1f} s"
                                  f"{'; ' + note if note else ''}\n")
                self._next = self.done + max(1, self.total // 10)
            self.stream.flush()
            return
        w = 30
        fill = int(w * self.done / max(self.total, 1))
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (w - fill)}] "
                          f"{self.done}/{self.total} {el:5.1f} s {note:<30}")
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def sweep(problem: Problem, param: str, values, workers: int | None = None,
          progress: bool = True, executor=None) -> SweepResult:
    """Simulate ``problem`` with ``param`` set to each of ``values`` (validated before any run)
    on ``executor`` (default: local processes, ``workers`` of them, all cores if None)."""
    for v in values:                          # bad values fail here, before anything runs
        problem.replace(**{param: v})
    t0 = time.perf_counter()
    n = executor_workers(executor) if executor is not None else min(
        workers or _cores(), len(values))
    rows = _map(_run_one, [(problem, param, v) for v in values], f"sweep {param}",
                [f"{param}={v}" for v in values], executor, workers, progress)
    return SweepResult(param, tuple(values), tuple(rows), time.perf_counter() - t0, n or 1)


def _cores() -> int:
    from .executor import cpu_count
    return cpu_count()
