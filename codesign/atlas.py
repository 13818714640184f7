"""Design atlas: the co-design optimum at every point of a grid of environments.

The paper compares two fixed designs over body drag × depth (its Fig. 9). A designer wants the
best design at every such point, and how much it beats a fixed one. ``atlas`` solves the
co-design problem (:func:`codesign.nlp.solve`, the same options as ``codesign solve``) at every
point of a grid over any physical fields (``body.drag_N``, ``medium.depth_scale``, …, one axis or
more), and simulates the fixed designs there for comparison.

Warm starts, deterministically
    The grid's points form a tree: the seed point (the grid's centre, index ⌊n/2⌋ on each axis)
    is solved first with the options' global multistart, on the executor; every other point's
    *parent* is its neighbour one step closer to the seed (breadth-first, axes in order, so the
    tree depends on the grid alone). A point is solved as soon as its parent is done, from the
    parent's solution (its design, cycle and multipliers, :class:`~codesign.nlp.WarmStart`; the
    nearest verified ancestor if the parent failed) and from the fixed designs as further starts.
    If that solve fails or is not verified, the point is solved again cold (its own design, the
    fixed designs and the options' multistart), and the cold answer kept if it is verified
    (``retried_cold`` in the row says so).
    Because the tree, not the order in which tasks finish, decides every warm start, the table is
    the same to round-off on one process, on local processes and on a Dask cluster.

Never worse than a design seen there
    The fixed designs are starts of every point's solve, so the optimum reported at a point is at
    least as good as each fixed design that the design space holds (the solve's own seen-check);
    ``in_design_space`` says which do (a tapered k− is not in a uniform-k− space: its start is
    its projection, and the optimum of the smaller space may well be below it).

Resumable
    Every finished point is written as it finishes to ``points/<index>/`` of the atlas folder
    (``point.json`` and, for a successful solve, ``solution.npz``), each point whole
    (:func:`codesign.results.write_bundle`). Rerunning the same command continues: points already
    stored are read, not recomputed (failed ones included: they are results), and their stored
    solutions warm-start their children exactly as in an uninterrupted run. The folder's
    ``atlas.yaml`` records the inputs; a folder of another atlas is refused. A task whose Dask
    worker dies is rerun by the scheduler; a local worker process that dies stops the run with
    that message, and the rerun continues from the stored points.
"""
from __future__ import annotations

import dataclasses
import itertools
import json
import math
import time
from collections import deque
from pathlib import Path

import numpy as np

from .problem import Problem
from .validate import ProblemError, load_yaml

# the paper's Fig. 9 designs: its GA optimum and the uniform "suboptimal" one [N·cm/rad]
PAPER_DESIGNS = {
    "paper optimal": {"design.k_plus": [700.0] * 4, "design.k_minus": [700.0, 47.0, 28.0, 12.0]},
    "paper suboptimal": {"design.k_plus": [700.0] * 4, "design.k_minus": [100.0] * 4},
}
MAX_POINTS = 10_000


@dataclasses.dataclass(frozen=True)
class Axis:
    """One grid axis: a dotted physical field and its values."""
    field: str
    values: tuple


def parse_axis(spec: str) -> Axis:
    """``field=lo:hi:count`` (count values from lo to hi, both included) or ``field=a,b,c``."""
    bad = (f"--grid {spec}: must be dotted.field=lo:hi:count (count >= 1 values, lo..hi "
           f"included) or dotted.field=v1,v2,...")
    if "=" not in spec:
        raise ProblemError(bad)
    field, rhs = (s.strip() for s in spec.split("=", 1))
    if not field or field.startswith("codesign"):
        raise ProblemError(f"--grid {spec}: the axis must be a physical field (e.g. body.drag_N), "
                           f"got {field!r}")
    try:
        if rhs.count(":") == 2:
            lo, hi, n = rhs.split(":")
            count = int(n)
            if not 1 <= count <= MAX_POINTS:
                raise ValueError
            vals = np.linspace(float(lo), float(hi), count).tolist()
        else:
            vals = [load_yaml(v) for v in rhs.split(",")]
            if not vals or any(isinstance(v, (list, dict)) or v is None for v in vals):
                raise ValueError
    except ValueError:
        raise ProblemError(bad) from None
    return Axis(field, tuple(vals))


def grid_problems(problem: Problem, axes) -> dict:
    """{index: problem at that grid point}, every point validated before any work."""
    fields = [a.field for a in axes]
    if len(set(fields)) != len(fields):
        raise ProblemError(f"--grid: each field at most once, got {fields}")
    n = math.prod(len(a.values) for a in axes)
    if n > MAX_POINTS:
        raise ProblemError(f"--grid: at most {MAX_POINTS} points, got {n}")
    out = {}
    for idx in itertools.product(*(range(len(a.values)) for a in axes)):
        out[idx] = problem.replace(**{a.field: a.values[i] for a, i in zip(axes, idx)})
    return out


def tree(shape) -> tuple[tuple, dict]:
    """(seed, {index: parent}) of the warm-start tree: breadth-first from the centre, each
    point's parent the first neighbour (axes in order, −1 before +1) that reached it."""
    seed = tuple(n // 2 for n in shape)
    parent = {seed: None}
    queue = deque([seed])
    while queue:
        cur = queue.popleft()
        for ax in range(len(shape)):
            for step in (-1, 1):
                nxt = cur[:ax] + (cur[ax] + step,) + cur[ax + 1:]
                if 0 <= nxt[ax] < shape[ax] and nxt not in parent:
                    parent[nxt] = cur
                    queue.append(nxt)
    return seed, parent


def _key(idx) -> str:
    return "p" + "_".join(f"{i:03d}" for i in idx)


def solve_point(task, executor=None) -> dict:
    """One grid point (a picklable task): the co-design solve from the warm start and the fixed
    designs, then each fixed design's limit cycle. Returns the row and the solution's npz."""
    from .executor import SerialExecutor
    from .model import params_from_problem
    from .nlp import WarmStart, solve
    from .nlp.design import DesignSpace
    from .simulate import limit_cycle
    idx, problem, options, warm_npz, warm_from, fixed = task
    t0 = time.perf_counter()
    space = DesignSpace.from_problem(problem, options)
    starts, in_space = [], {}
    for name, over in fixed.items():
        try:
            fx = problem.replace(**over)
        except ProblemError:                  # a fixed design that does not fit this mechanism
            in_space[name] = False
            continue
        d = space.start(fx)
        starts.append(space.as_dict(d))
        # the design space holds it exactly (else the start is its projection, e.g. a
        # tapered k− onto a uniform one, and the optimum need not beat it)
        in_space[name] = bool(np.array_equal(
            params_from_problem(problem.replace(**space.overrides(d))), params_from_problem(fx)))
    warm = WarmStart.from_npz(warm_npz) if warm_npz is not None else None
    ex = executor or SerialExecutor()
    sol = solve(problem, options, warm_start=warm, starts=starts, executor=ex)
    retried = None
    if warm is not None and not (sol.success and sol.verified):
        # the neighbour's solution did not carry over (its cycle does not solve here, or the
        # solve stopped unverified): solve this point cold, from its own design, the fixed
        # designs and the options' multistart, and keep the cold answer if it is verified
        cold = solve(problem, options, starts=starts, executor=ex)
        retried = f"warm start from {_key(warm_from)} gave {sol.status} (verified = " \
                  f"{sol.verified}); solved cold: {cold.status} (verified = {cold.verified})"
        if cold.success and cold.verified:
            sol, warm_from = cold, None
    fixed_rows = {}
    for name, over in fixed.items():
        try:
            lc = limit_cycle(problem.replace(**over), steps_per_cycle=options.steps_per_cycle)
            fixed_rows[name] = {"cycle_displacement_cm": lc.cycle_displacement_cm,
                                "torque_cost_N2cm2": lc.torque_cost_N2cm2,
                                "converged": bool(lc.converged), "in_design_space":
                                in_space.get(name, False)}
        except ProblemError as exc:
            fixed_rows[name] = {"cycle_displacement_cm": math.nan, "torque_cost_N2cm2": math.nan,
                                "converged": False, "in_design_space": False,
                                "message": str(exc)}
    row = {"index": list(idx), "status": sol.status, "success": bool(sol.success),
           "verified": bool(sol.verified), "message": sol.message, "design": sol.design,
           "design_full": sol.design_full, "cycle_displacement_cm": sol.cycle_displacement_cm,
           "torque_cost_N2cm2": sol.torque_cost_N2cm2, "warm_from": warm_from,
           "iterations": sol.iterations.get("total") if isinstance(sol.iterations, dict)
           else sol.iterations, "fixed": fixed_rows, "retried_cold": retried,
           "wall_time_s": time.perf_counter() - t0}
    npz = sol.warm_start.to_npz() if (sol.success and sol.warm_start is not None) else None
    return {"row": row, "npz": npz}


@dataclasses.dataclass
class AtlasResult:
    problem: Problem
    options: object
    axes: tuple
    rows: dict                        # index → row (see solve_point)
    fixed: dict                       # name → overrides
    computed: int                     # points solved by this run (the rest were stored)
    wall_time_s: float

    @property
    def shape(self) -> tuple:
        return tuple(len(a.values) for a in self.axes)

    def coords(self, idx) -> dict:
        return {a.field: a.values[i] for a, i in zip(self.axes, idx)}

    def ok(self, idx) -> bool:
        r = self.rows[idx]
        return bool(r["success"] and r["verified"])

    def grid(self, key: str, fixed: str | None = None) -> np.ndarray:
        """A value over the grid (NaN where failed): ``cycle_displacement_cm``, a design name,
        or with ``fixed`` that design's figure."""
        Z = np.full(self.shape, np.nan)
        for idx, r in self.rows.items():
            if fixed is not None:             # only a fixed design's converged limit cycle
                f = r["fixed"].get(fixed, {})
                Z[idx] = f.get(key, np.nan) if f.get("converged") else np.nan
            elif key in r["design"]:
                Z[idx] = r["design"][key]
            elif key in r and isinstance(r[key], (int, float)):
                Z[idx] = r[key]                # a failed point has no design: NaN there
        return Z

    def table(self) -> tuple[list, list]:
        """(header, rows) of the CSV: grid coordinates, status, figures, one column per design
        value and per fixed design's Δx and gain (full precision)."""
        names = sorted({n for r in self.rows.values() for n in r["design"]})
        fixed = list(self.fixed)
        header = ([a.field for a in self.axes] + ["status", "success", "verified",
                  "cycle_displacement_cm", "torque_cost_N2cm2", "warm_from"] + names +
                  [f"{f} cycle_displacement_cm" for f in fixed] +
                  [f"{f} converged" for f in fixed] +
                  [f"gain over {f} cm" for f in fixed])
        rows = []
        for idx in sorted(self.rows):
            r = self.rows[idx]
            fr = [r["fixed"].get(f, {}) for f in fixed]
            fx = [f.get("cycle_displacement_cm", math.nan) for f in fr]
            ok = [bool(f.get("converged")) for f in fr]
            rows.append([a.values[i] for a, i in zip(self.axes, idx)] +
                        [r["status"], r["success"], r["verified"], r["cycle_displacement_cm"],
                         r["torque_cost_N2cm2"], _key(r["warm_from"]) if r["warm_from"] else ""]
                        + [r["design"].get(n, math.nan) for n in names] + fx + ok +
                        [r["cycle_displacement_cm"] - v if c else math.nan
                         for v, c in zip(fx, ok)])      # no gain over an unconverged cycle
        return header, rows

    def summary(self) -> dict:
        from .results import provenance
        return {"kind": "atlas", "problem": self.problem.name,
                "axes": [{"field": a.field, "values": list(a.values)} for a in self.axes],
                "free": list(self.options.free), "objective": self.options.objective,
                "fixed_designs": self.fixed, "points": [
                    {**self.coords(i), **self.rows[i]} for i in sorted(self.rows)],
                "failed_or_unverified": [list(i) for i in sorted(self.rows) if not self.ok(i)],
                "computed_this_run": self.computed, "wall_time_s": self.wall_time_s,
                "provenance": provenance()}


def inputs_yaml(problem, options, axes, fixed) -> str:
    """atlas.yaml: what an atlas folder holds the results of (compared on a rerun)."""
    from .results import bundle_yaml
    return bundle_yaml(problem, options) + "atlas:\n" + json.dumps(
        {"axes": [{"field": a.field, "values": list(a.values)} for a in axes],
         "fixed": fixed}, sort_keys=True) + "\n"


def _stored(folder: Path | None) -> dict:
    """{index: (row, npz or None)} of the points stored under ``folder/points``."""
    out = {}
    if folder is None or not (folder / "points").is_dir():
        return out
    for d in sorted((folder / "points").iterdir()):
        f = d / "point.json"
        if d.name.startswith(".") or not f.is_file():
            continue
        row = _nan_for_none(json.loads(f.read_text()))
        npz = (d / "solution.npz").read_bytes() if (d / "solution.npz").is_file() else None
        row["warm_from"] = tuple(row["warm_from"]) if row["warm_from"] else None
        out[tuple(row["index"])] = (row, npz)
    return out


def _nan_for_none(row: dict) -> dict:
    """JSON has no NaN (it is written as null): the figures of a failed point back as NaN."""
    for k in ("cycle_displacement_cm", "torque_cost_N2cm2"):
        if row.get(k) is None:
            row[k] = math.nan
    for f in row.get("fixed", {}).values():
        for k in ("cycle_displacement_cm", "torque_cost_N2cm2"):
            if f.get(k) is None:
                f[k] = math.nan
    return row


def _store(folder: Path | None, idx, out: dict) -> None:
    if folder is None:
        return
    from .results import to_json, write_bundle
    files = {"point.json": to_json(out["row"])}
    if out["npz"] is not None:
        files["solution.npz"] = out["npz"]
    write_bundle(folder / "points" / _key(idx), files)


def atlas(problem: Problem, options, axes, *, fixed: dict | None = None, executor=None,
          folder: str | Path | None = None, progress=None) -> AtlasResult:
    """Co-design at every grid point (module docstring). ``axes``: :class:`Axis` list (or
    ``--grid`` strings); ``fixed``: {name: overrides} compared at every point (default
    :data:`PAPER_DESIGNS`); ``folder``: where points are stored as they finish and read back
    on a rerun (None: nothing stored); ``executor``: where the points run (default: local
    processes on all cores)."""
    from .executor import local_executor, wait_first
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    axes = tuple(parse_axis(a) if isinstance(a, str) else a for a in axes)
    if not axes:
        raise ProblemError("--grid: at least one axis, e.g. --grid body.drag_N=0:22:12")
    if not options.free:
        raise ProblemError("codesign.free: nothing to choose; pass --free design.k_minus")
    fixed = dict(PAPER_DESIGNS if fixed is None else fixed)
    problems = grid_problems(problem, axes)
    shape = tuple(len(a.values) for a in axes)
    seed, parent = tree(shape)
    folder = Path(folder) if folder is not None else None
    stored = _stored(folder)
    rows = {i: r for i, (r, _) in stored.items()}
    npz = {i: z for i, (_, z) in stored.items()}
    computed = 0
    total = len(problems)
    if stored:
        say(f"{len(stored)} of {total} points stored by an earlier run: continuing")

    def task(idx):
        src = parent[idx]
        while src is not None and npz.get(src) is None:     # nearest verified ancestor
            src = parent[src]
        return (idx, problems[idx], options, npz.get(src) if src else None, src, fixed)

    def record(idx, out):
        nonlocal computed
        rows[idx], npz[idx] = out["row"], out["npz"]
        computed += 1
        _store(folder, idx, out)
        r = out["row"]
        say(f"point {len(rows)}/{total} {_key(idx)} "
            f"({', '.join(f'{a.field}={a.values[i]:.4g}' for a, i in zip(axes, idx))}): "
            f"{r['status']}{'' if r['verified'] else ', NOT verified'}, "
            f"Δx {r['cycle_displacement_cm']:.4f} cm/cycle ({r['wall_time_s']:.1f} s)")

    with local_executor(executor) as ex:
        if seed not in rows:
            say(f"seed point {_key(seed)}: global search ({options.multistart} further starts)")
            record(seed, solve_point(task(seed), executor=ex))
        running = {}
        while len(rows) < total:
            ready = [i for i in parent if i not in rows and i not in running
                     and parent[i] in rows]
            for idx in ready:
                running[idx] = ex.submit(solve_point, task(idx))
            if not running:
                raise RuntimeError("atlas: no point is ready and none is running")
            done_futs = wait_first(running.values())
            for idx in [i for i, f in running.items() if f in done_futs]:
                record(idx, running.pop(idx).result())
    return AtlasResult(problem, options, axes, rows, fixed, computed, time.perf_counter() - t0)


def _label(field: str) -> str:
    from .problem import unit_of
    u = unit_of(field)
    return f"{field} [{u}]" if u else f"{field} [–]"


def atlas_figure(res: AtlasResult):
    """Maps over the first two axes (first axis across, second up; a line plot for one axis):
    the optimal Δx, each optimal design value, and the gain over each fixed design (blue: the
    co-designed optimum ahead); failed or unverified points crossed and left blank."""
    import matplotlib.pyplot as plt
    names = sorted({n for r in res.rows.values() for n in r["design"]})
    panels = ([("cycle_displacement_cm", None, "optimal Δx [cm/cycle]", "viridis")] +
              [(n, None, f"optimal {n} [N·cm/rad]" if n.startswith("k_") else f"optimal {n}",
                "cividis") for n in names] +
              [("gain", f, f"gain over {f} [cm/cycle]\n(blue: co-design ahead)", "RdBu")
               for f in res.fixed])
    ncol = min(4, len(panels))
    nrow = -(-len(panels) // ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.4 * ncol, 3.8 * nrow), squeeze=False)
    bad = np.array([not res.ok(i) for i in sorted(res.rows)]).reshape(res.shape)
    ax0, ax1 = res.axes[0], res.axes[1] if len(res.axes) > 1 else None
    for ax, (key, fx, title, cmap) in zip(axs.flat, panels):
        if key == "gain":
            Z = res.grid("cycle_displacement_cm") - res.grid("cycle_displacement_cm", fixed=fx)
        else:
            Z = res.grid(key)
        if ax1 is None:
            ax.plot(ax0.values, Z, "o-")
            ax.plot(np.asarray(ax0.values)[bad], Z[bad], "rx", ms=10)
            ax.set_xlabel(_label(ax0.field))
        else:
            Z2 = Z if Z.ndim == 2 else Z.reshape(res.shape[0], res.shape[1], -1)[:, :, 0]
            b2 = bad if bad.ndim == 2 else bad.reshape(res.shape[0], res.shape[1], -1)[:, :, 0]
            kw = {}
            if key == "gain":
                m = np.nanmax(np.abs(Z2)) if np.isfinite(Z2).any() else 1.0
                kw = dict(vmin=-m, vmax=m)
            im = ax.pcolormesh(ax0.values, ax1.values, Z2.T, cmap=cmap, shading="nearest", **kw)
            fig.colorbar(im, ax=ax)
            xi, yi = np.nonzero(b2)
            ax.plot(np.asarray(ax0.values)[xi], np.asarray(ax1.values)[yi], "kx", ms=9)
            ax.set_xlabel(_label(ax0.field))
            ax.set_ylabel(_label(ax1.field))
        ax.set_title(title, fontsize=9)
    for ax in list(axs.flat)[len(panels):]:
        ax.set_visible(False)
    extra = f"; maps at the first value of {', '.join(a.field for a in res.axes[2:])}" \
        if len(res.axes) > 2 else ""
    fig.suptitle(f"{res.problem.name}: co-design atlas, free {', '.join(res.options.free)} "
                 f"({bad.sum()} of {bad.size} points failed or unverified: marked ×){extra}",
                 fontsize=10)
    fig.tight_layout()
    return fig


def atlas_markdown(res: AtlasResult, command: str = "") -> str:
    """A report section from an atlas: what was solved, the optimal Δx over the grid, and the
    gain over each fixed design (min / median / max, and where a fixed design does better)."""
    dx = res.grid("cycle_displacement_cm")
    okm = np.array([[res.ok(i)] for i in sorted(res.rows)]).reshape(res.shape)
    good = dx[okm]
    lines = [f"Co-design at each of {dx.size} grid points "
             f"({' × '.join(f'{a.field} {min(a.values):g}…{max(a.values):g} ({len(a.values)})' for a in res.axes)}), "
             f"free {', '.join(res.options.free)}, objective {res.options.objective}, "
             f"N = {res.options.steps_per_cycle} steps/cycle; the seed point (grid centre) from "
             f"{res.options.multistart + 1} starts, every other point warm-started from its "
             f"neighbour towards the seed and from the fixed designs. "
             f"{int(okm.sum())} of {dx.size} points converged and verified"
             + (f"; failed or unverified: {', '.join(_key(i) for i in sorted(res.rows) if not res.ok(i))}"
                if not okm.all() else "") + ".", ""]
    if command:
        lines[0] = f"`{command}`\n\n" + lines[0]
    lines += ["| figure (verified points) | min | median | max |", "|---|---|---|---|",
              f"| optimal Δx [cm/cycle] | {np.min(good):.3f} | {np.median(good):.3f} | "
              f"{np.max(good):.3f} |" if good.size else "| optimal Δx | – | – | – |"]
    for name in res.fixed:
        fx = res.grid("cycle_displacement_cm", fixed=name)
        g = (dx - fx)[okm & np.isfinite(fx)]
        if g.size:
            lines.append(f"| gain over {name} [cm/cycle] | {g.min():.3f} | {np.median(g):.3f} "
                         f"| {g.max():.3f} |")
    for name in res.fixed:
        fx = res.grid("cycle_displacement_cm", fixed=name)
        G = np.where(okm & np.isfinite(fx), dx - fx, np.nan)
        g = G[np.isfinite(G)]
        inside = all(r["fixed"].get(name, {}).get("in_design_space") for r in res.rows.values())
        if g.size:
            at = np.unravel_index(int(np.nanargmax(G)), G.shape)
            where = ", ".join(f"{a.field} = {a.values[i]:g}" for a, i in zip(res.axes, at))
            lines += ["", f"{name}: the co-designed optimum is ahead at {int((g > 1e-4).sum())} "
                          f"of {g.size} verified points, level (within 1e-4 cm) at "
                          f"{int((abs(g) <= 1e-4).sum())}, behind at {int((g < -1e-4).sum())}"
                          + ("" if inside else " (this design is outside the design space)")
                          + f"; the largest gain, {G[at]:.3f} cm/cycle, is at {where} "
                            f"({dx[at]:.3f} against {fx[at]:.3f} cm/cycle)."]
    for name in res.fixed:
        bad = sum(not r["fixed"].get(name, {}).get("converged") for r in res.rows.values())
        if bad:
            lines += ["", f"{name}: its limit cycle did not converge at {bad} points; no gain "
                          f"is stated there (blank in the maps, NaN in the table)."]
    retried = [r for r in res.rows.values() if r.get("retried_cold")]
    if retried:
        lines += ["", f"{len(retried)} points were solved again cold after their warm start "
                      f"failed or was not verified."]
    return "\n".join(lines) + "\n"


def load_atlas(folder: str | Path) -> AtlasResult:
    """An atlas back from its folder's ``atlas.json`` and ``problem.yaml``."""
    from .nlp import load_options
    from .problem import load_problem
    folder = Path(folder)
    s = json.loads((folder / "atlas.json").read_text())
    problem = load_problem(folder / "problem.yaml")
    options = load_options(folder / "problem.yaml")
    axes = tuple(Axis(a["field"], tuple(a["values"])) for a in s["axes"])
    keys = {a.field for a in axes}
    rows = {}
    for pt in s["points"]:
        row = _nan_for_none({k: v for k, v in pt.items() if k not in keys})
        row["warm_from"] = tuple(row["warm_from"]) if row.get("warm_from") else None
        rows[tuple(pt["index"])] = row
    return AtlasResult(problem, options, axes, rows, s["fixed_designs"],
                       s["computed_this_run"], s["wall_time_s"])
