"""Pareto fronts of displacement per cycle (maximised) against torque cost ⟨T²⟩ (minimised).

ε-constraint method: the two ends are the unconstrained solves (maximum Δx, with the options'
multistart; minimum ⟨T²⟩, one start: its optimum is the soft, nearly motionless limit, where a
start costs ~17 s of slow creeping cycles and a global search buys nothing), and between them
``points − 2`` budgets ε, evenly spaced in ⟨T²⟩, each solved (one start each; the global
information comes from the retries below) as

    max Δx  subject to  ⟨T²⟩ ≤ ε,

from the highest budget down, each warm-started from its neighbour's solution (design, cycle and
multipliers; the nearest one IPOPT converged at, verified or not); a point whose warm solve does
not converge is retried cold from the problem's own design. A
point whose budget is slack (⟨T²⟩ below it: a local optimum, a hole in the front, verified or
not) is solved again from its neighbours' designs on both sides and from the ends' multistart
optima; the better answer stays (a verified one over an unverified one, else more Δx), and each
point says which start won. Exact repeats are dropped.
The front is read against its reference points (:func:`reference_points`: the problem as
given and, when its stroke is not the paper's triangle, the triangle with the same design, each
on its limit cycle). Every point is verified by re-simulation (see :mod:`codesign.nlp.verify`).
Failed or unverified points stay in the table, flagged; the non-dominated filter runs over the
verified points only.
The objective of each point is set on the :class:`~codesign.nlp.SolveOptions`, never on the
problem.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from .nlp import SolveOptions, solve
from .nlp.solver import SUCCESS
from .problem import Problem, ProblemError
from .results import provenance


def non_dominated(dx, t2) -> np.ndarray:
    """Mask of points not dominated in (max Δx, min ⟨T²⟩). A point is dominated when another has
    Δx ≥ and ⟨T²⟩ ≤ with at least one strict; equal points do not dominate each other."""
    dx, t2 = np.asarray(dx, float), np.asarray(t2, float)
    n = len(dx)
    keep = np.ones(n, bool)
    order = np.lexsort((-dx, t2))              # by ⟨T²⟩ ascending, then Δx descending
    best = -np.inf
    best_t = None
    for i in order:
        if dx[i] > best:
            best, best_t = dx[i], t2[i]
        elif dx[i] == best and t2[i] == best_t:
            pass                               # an exact duplicate of the current best
        else:
            keep[i] = False
    return keep


@dataclass(frozen=True)
class ParetoPoint:
    budget_N2cm2: float | None      # ε of the ε-constraint (None at the two ends)
    kind: str                       # "max_displacement", "min_torque_cost" or "budget"
    success: bool
    status: str
    verified: bool
    warm: bool                      # solved warm (True) or cold
    cycle_displacement_cm: float
    torque_cost_N2cm2: float
    design: dict
    design_full: dict
    iterations: int
    wall_time_s: float
    message: str
    non_dominated: bool = False
    start: str = ""                 # which start won: "warm", "cold", "retry: <from where>"

    def row(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class ParetoFront:
    """A front: its points (both ends and the budget points), how long it took, and what it
    was computed from (``problem``: the Problem object; ``name``: its name)."""
    name: str
    free: tuple
    points: tuple
    wall_time_s: float
    iterations: int
    problem: Problem | None = field(default=None, repr=False)
    options: SolveOptions | None = field(default=None, repr=False)
    provenance: dict = field(default_factory=dict, repr=False)
    references: tuple = ()          # the problem as given, the paper's triangle: limit cycles

    def summary(self) -> dict:
        """The JSON summary, as ``pareto.json`` holds it."""
        return {"kind": "pareto", "problem": self.name, "free": list(self.free),
                "points": [p.row() for p in self.points], "wall_time_s": self.wall_time_s,
                "iterations": self.iterations, "references": list(self.references),
                "options": None if self.options is None else self.options.to_dict(),
                "provenance": self.provenance}

    def save(self, out_dir, plot: bool = True):
        """Write the bundle (problem.yaml, pareto.json, pareto.csv, pareto.png)."""
        from .results import save_front
        return save_front(self, out_dir, plot=plot)

    def arrays(self):
        dx = np.array([p.cycle_displacement_cm for p in self.points])
        t2 = np.array([p.torque_cost_N2cm2 for p in self.points])
        ok = np.array([p.success and p.verified for p in self.points])
        nd = np.array([p.non_dominated for p in self.points])
        return dx, t2, ok, nd


def _point(sol, kind, budget, warm, t0, start=None) -> ParetoPoint:
    won = next((s["from"] for s in sol.starts if s.get("won")), "")
    return ParetoPoint(budget, kind, sol.success, sol.status, sol.verified, warm,
                       sol.cycle_displacement_cm, sol.torque_cost_N2cm2, sol.design,
                       sol.design_full, sol.iterations["total"], time.perf_counter() - t0,
                       sol.message, start=start or ("warm" if warm else won or "cold"))


def _converged(sol) -> bool:
    """Whether IPOPT converged (verified or not): its cycle and multipliers are a KKT point of
    the NLP, so they warm-start the next budget. Verification is a claim about the physical
    motion (the cycle reached from rest, at half the time step), and a cold start does not
    change it: in the measured fronts, no cold retry of a converged but unverified warm solve
    was ever verified (docs/CODESIGN.md)."""
    return sol.status in SUCCESS


SLACK_RTOL = 1e-4     # a budget point with ⟨T²⟩ below (1 − this) × budget is a local optimum


def _slack(p: ParetoPoint) -> bool:
    """Whether IPOPT converged (verified or not) at a budget point with budget to spare: a
    local optimum. An unverified one is a hole too (the --quick joint-wise front's first
    budget, 4 305 N²·cm², ended at 0.0869 cm/cycle with ⟨T²⟩ 593, unverified, and was kept)."""
    return (p.kind == "budget" and _converged(p) and
            p.torque_cost_N2cm2 < (1 - SLACK_RTOL) * p.budget_N2cm2)


def _dominated_by_neighbour(out: list, i: int) -> bool:
    """Whether a verified neighbour has at least the displacement at no more torque."""
    p = out[i]
    return any(0 <= j < len(out) and out[j].success and out[j].verified and
               out[j].cycle_displacement_cm > p.cycle_displacement_cm + 1e-9 and
               out[j].torque_cost_N2cm2 <= p.torque_cost_N2cm2 for j in (i - 1, i + 1))


def _fill_holes(run, out: list, end_optima: list, say, passes: int = 3) -> list:
    """Re-solve every budget point whose budget is slack, or that a neighbour dominates (a local
    optimum left a hole), from the designs of its verified neighbours on both sides and the
    ends' multistart optima; keep the better of the two (more Δx within the budget). A point
    that improves can expose its neighbours as holes: up to ``passes`` sweeps, until none
    changes; each point is retried at most once. A verified answer replaces an unverified
    point whatever its Δx: only verified points make the front."""
    out, tried = list(out), set()
    for _ in range(passes):
        before = [p.cycle_displacement_cm for p in out]
        out = _fill_pass(run, out, end_optima, say, tried)
        if before == [p.cycle_displacement_cm for p in out]:
            break
    return out


def _fill_pass(run, out: list, end_optima: list, say, tried: set) -> list:
    for i, p in enumerate(out):
        if p.kind != "budget" or i in tried or not (_slack(p) or _dominated_by_neighbour(out, i)):
            continue
        tried.add(i)
        starts = [q.design for j, q in enumerate(out) if abs(j - i) == 1 and q.success
                  and q.verified and q.design] + list(end_optima)
        if not starts:
            continue
        t0 = time.perf_counter()
        sol = run("max_displacement_within_budget", p.budget_N2cm2, None, starts)
        say(f"  budget {p.budget_N2cm2:.5g} left a hole (⟨T²⟩ {p.torque_cost_N2cm2:.5g}): retried "
            f"from {len(starts)} designs ({len(sol.starts)} distinct starts with the problem's "
            f"own) → Δx {sol.cycle_displacement_cm:.4f} cm "
            f"({sol.status}, verified={sol.verified})")
        if sol.success and sol.verified and (
                not (p.success and p.verified) or
                sol.cycle_displacement_cm > p.cycle_displacement_cm):
            won = next((s["from"] for s in sol.starts if s.get("won")), "start")
            out[i] = _point(sol, "budget", p.budget_N2cm2, False, t0,
                            start=f"retry: {won}")
    return out


def _without_duplicates(points: list) -> tuple[list, int]:
    """The points with exact repeats (the same design and figures) dropped, first kept."""
    kept: list = []
    for p in points:
        same = [q for q in kept if q.design and q.design.keys() == p.design.keys()
                and all(abs(q.design[k] - p.design[k]) <= 1e-6 * max(1.0, abs(q.design[k]))
                        for k in p.design)
                and abs(q.cycle_displacement_cm - p.cycle_displacement_cm) <= 1e-9]
        if not same:
            kept.append(p)
    return kept, len(points) - len(kept)


def front_rows(front: ParetoFront):
    """CSV header and rows of a front: one column per design variable, full precision."""
    names = []
    for p in front.points:
        names += [n for n in p.design if n not in names]
    header = ["kind", "budget_N2cm2", "cycle_displacement_cm", "torque_cost_N2cm2", "status",
              "verified", "non_dominated", "warm", "start", "iterations", "wall_time_s"] + names
    rows = [[p.kind, p.budget_N2cm2 if p.budget_N2cm2 is not None else float("nan"),
             p.cycle_displacement_cm, p.torque_cost_N2cm2, p.status, p.verified, p.non_dominated,
             p.warm, p.start, p.iterations, p.wall_time_s] +
            [p.design.get(n, float("nan")) for n in names]
            for p in front.points]
    return header, rows


def pareto_front(problem: Problem, options: SolveOptions, points: int = 10, *, warm: bool = True,
                 progress=None, cache=None, executor=None) -> ParetoFront:
    """ε-constraint front of ``problem`` over ``options.free`` with ``points`` points.
    ``executor`` runs the multistart of the max-Δx end (default: local processes); the other
    points are a warm-started chain, one after another."""
    if points < 2:
        raise ValueError("points: must be >= 2 (the two ends of the front)")
    say = progress or (lambda msg: None)
    t_all = time.perf_counter()

    def run(objective, budget=None, warm_start=None, starts=(), single=False):
        opts = options.replace(objective=objective, torque_budget_N2cm2=budget,
                               min_displacement_cm=None)
        if starts or single:
            opts = opts.replace(multistart=0)
        return solve(problem, opts, warm_start=warm_start, starts=starts, cache=cache,
                     executor=executor)

    t0 = time.perf_counter()
    top = run("max_displacement")
    refs = reference_points(problem, options.steps_per_cycle)
    for r in refs:
        say(f"{r['label']}: Δx {r['cycle_displacement_cm']:.4f} cm at ⟨T²⟩ "
            f"{r['torque_cost_N2cm2']:.5g} N²·cm² ({r['message']})")
    out = [_point(top, "max_displacement", None, False, t0)]
    say(f"point 1/{points}: max Δx {top.cycle_displacement_cm:.4f} cm at ⟨T²⟩ "
        f"{top.torque_cost_N2cm2:.5g} ({top.status}, verified={top.verified})")
    t0 = time.perf_counter()
    low = run("min_torque_cost", single=True)
    say(f"point {points}/{points}: min ⟨T²⟩ {low.torque_cost_N2cm2:.5g} at Δx "
        f"{low.cycle_displacement_cm:.4f} cm ({low.status}, verified={low.verified})")
    low_point = _point(low, "min_torque_cost", None, False, t0)
    # the budgets span the two ends; an unverified low end still bounds the range (it is flagged)
    if top.success and np.isfinite(low.torque_cost_N2cm2) and points > 2:
        budgets = np.linspace(top.torque_cost_N2cm2, low.torque_cost_N2cm2, points)[1:-1]
        prev = top                       # top.success: converged and verified
        for i, b in enumerate(budgets):
            t0 = time.perf_counter()
            used_warm = warm
            sol = run("max_displacement_within_budget", float(b),
                      prev.warm_start if used_warm else None, single=True)
            if used_warm and not _converged(sol):
                say(f"  budget {b:.5g}: warm solve {sol.status}; retrying cold")
                sol, used_warm = run("max_displacement_within_budget", float(b),
                                     single=True), False
            out.append(_point(sol, "budget", float(b), used_warm, t0))
            say(f"point {i + 2}/{points}: ⟨T²⟩ ≤ {b:.5g}: Δx {sol.cycle_displacement_cm:.4f} cm, "
                f"⟨T²⟩ {sol.torque_cost_N2cm2:.5g} ({sol.status}, verified={sol.verified}, "
                f"{'warm' if used_warm else 'cold'}, {sol.iterations['total']} it)")
            prev = sol if _converged(sol) else prev
    out.append(low_point)
    out = _fill_holes(run, out, [o["design"] for o in top.optima + low.optima], say)
    out, dropped = _without_duplicates(out)
    if dropped:
        say(f"{dropped} duplicated point(s) dropped (the same design and figures)")
    return ParetoFront(problem.name, tuple(options.free), tuple(_mark_non_dominated(out)),
                       time.perf_counter() - t_all, int(sum(p.iterations for p in out)),
                       problem=problem, options=options, provenance=provenance(),
                       references=tuple(refs))


def reference_points(problem: Problem, steps_per_cycle: int | None = None) -> list:
    """The points a front is read against, each on its limit cycle at the front's N: the
    problem as given (its design and its stroke) and, when its stroke is not the paper's
    triangle, the paper's triangle with the same design."""
    from .simulate import limit_cycle
    st = problem.stroke
    cases = [("the problem as given (" + (
        f"triangle stroke, power fraction {st.power_fraction:g}" if st.shape == "triangle"
        else f"spline stroke, {len(st.knots_deg)} knots") + ")", problem)]
    if not (st.shape == "triangle" and st.power_fraction == 0.5):
        try:
            cases.append(("the paper's triangle stroke, same design",
                          problem.replace(**{"stroke.shape": "triangle", "stroke.knots_deg": None,
                                             "stroke.power_fraction": 0.5})))
        except ProblemError:              # the triangle breaks this problem's range or rate
            pass
    out = []
    for label, pr in cases:
        lc = limit_cycle(pr, steps_per_cycle=steps_per_cycle)
        out.append({"label": label, "cycle_displacement_cm": float(lc.cycle_displacement_cm),
                    "torque_cost_N2cm2": float(lc.torque_cost_N2cm2),
                    "converged": bool(lc.converged), "message": lc.message})
    return out


def _mark_non_dominated(points: list) -> list:
    """The points with ``non_dominated`` set by the filter over the verified ones."""
    dx = np.array([p.cycle_displacement_cm for p in points])
    t2 = np.array([p.torque_cost_N2cm2 for p in points])
    good = np.array([p.success and p.verified for p in points])
    mask = np.zeros(len(points), bool)
    if good.any():
        mask[np.flatnonzero(good)] = non_dominated(dx[good], t2[good])
    return [dataclasses.replace(p, non_dominated=bool(m)) for p, m in zip(points, mask)]
