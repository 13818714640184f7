"""The paper's design families on one normalised figure (its Fig. 7, as Pareto fronts).

Families (reference mechanism and medium):
- joint-wise asymmetric: k+ and k− per passive joint free (8 variables);
- uniform asymmetric: one k− for every joint, k+ = 700 N·cm/rad (1 variable);
- symmetric: k+ = k− per joint (4 variables);
- hard stop: θ_low (the same on every joint) swept by forward simulation, 0° to −90°;
- fully actuated: every joint driven, each distal joint along its own spline (4 × 12 knots, no
  springs; :mod:`codesign.actuated`), cost ⟨ΣT²⟩ over every motor — the yardstick for what the
  passive joints achieve. With it, the fraction of the fully actuated displacement that the best
  compliant design reaches at its own torque cost (:class:`Fraction`).
Every figure is the limit-cycle displacement per cycle and ⟨T²⟩ on the NLP's grid, divided by
the same figures of the hard-stop design θ_low = −45° (docs/MODEL.md's reference design).
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from .nlp import SolveOptions
from .pareto import ParetoFront, pareto_front
from .problem import Problem
from .simulate import limit_cycle

FAMILIES = ("joint-wise asymmetric", "uniform asymmetric", "symmetric")
ACTUATED = "fully actuated"
ACTUATED_SPAN = (0.5, 2.0)     # its budgets: this span of the reference's ⟨T²⟩, geometric


def family_problem(reference: Problem, family: str,
                   options: SolveOptions | None = None) -> tuple[Problem, SolveOptions]:
    """The problem and solver settings of one design family (``options``' grid and tolerances
    are kept; its free fields are the family's)."""
    m = reference.mechanism.passive_joints
    options = options or SolveOptions()
    if family == "joint-wise asymmetric":
        return (reference.replace(**{"design.spring": "asymmetric", "design.k_plus": [700.0] * m,
                                     "design.k_minus": [100.0] * m}),
                options.replace(free=("design.k_plus", "design.k_minus")))
    if family == "uniform asymmetric":
        return (reference.replace(**{"design.spring": "asymmetric", "design.k_plus": 700.0,
                                     "design.k_minus": 100.0}),
                options.replace(free=("design.k_minus",)))
    if family == "symmetric":
        return (reference.replace(**{"design.spring": "symmetric", "design.k_plus": [100.0] * m,
                                     "design.k_minus": [100.0] * m}),
                options.replace(free=("design.k_plus",)))
    raise ValueError(f"family: must be one of {', '.join(FAMILIES)}, got {family!r}")


@dataclasses.dataclass(frozen=True)
class HardStopPoint:
    theta_low_deg: float
    success: bool
    converged: bool
    cycle_displacement_cm: float
    torque_cost_N2cm2: float
    message: str


def _hard_stop_point(task) -> HardStopPoint:
    reference, th, N = task
    pr = reference.replace(**{"design.spring": "hard_stop", "design.theta_low_deg": float(th)})
    lc = limit_cycle(pr, steps_per_cycle=N, max_cycles=300, tol=1e-8)
    return HardStopPoint(float(th), lc.last.success, lc.converged, lc.cycle_displacement_cm,
                         lc.torque_cost_N2cm2, lc.message)


def hard_stop_family(reference: Problem, thetas, N: int, executor=None) -> list[HardStopPoint]:
    """The hard stop's limit cycle at each θ_low (independent tasks on ``executor``; default:
    this process)."""
    from .executor import SerialExecutor
    ex = executor or SerialExecutor()
    return list(ex.map(_hard_stop_point, [(reference, th, N) for th in thetas]))


def _family_front(task) -> ParetoFront:
    """One family's front (a picklable task; its solves run in the worker's own process)."""
    from .executor import SerialExecutor
    reference, fam, options, points = task
    pr, opts = family_problem(reference, fam, options)
    return pareto_front(pr, opts, points, executor=SerialExecutor())


def _actuated_front(task):
    from .actuated import actuated_front
    reference, budgets, N = task
    return actuated_front(reference, budgets, N)


def _front_task(task):
    """One family's front: a compliant family's ParetoFront, or the fully actuated points."""
    return _actuated_front(task[1]) if task[0] == ACTUATED else _family_front(task[1])


@dataclasses.dataclass(frozen=True)
class Fraction:
    """The best compliant design (largest verified Δx of the compliant fronts) against the fully
    actuated limb's largest Δx at the same torque cost (⟨ΣT²⟩ ≤ the design's ⟨T²⟩)."""
    family: str
    compliant_cm: float
    torque_cost_N2cm2: float
    actuated_cm: float
    actuated_verified: bool
    fraction: float

    def sentence(self) -> str:
        return (f"the best compliant design ({self.family}, {self.compliant_cm:.4f} cm/cycle at "
                f"⟨T²⟩ {self.torque_cost_N2cm2:.5g} N²·cm²) reaches at most {self.fraction:.1%} "
                f"of the fully actuated limb's displacement at the same torque cost (its best "
                f"converged solve there: {self.actuated_cm:.4f} cm/cycle, a local optimum"
                + ("" if self.actuated_verified else ", NOT verified") + ")")


@dataclasses.dataclass(frozen=True)
class Families:
    reference_cm: float               # Δx per cycle of the hard stop at −45° [cm]
    reference_N2cm2: float            # its ⟨T²⟩
    fronts: dict                      # family → ParetoFront
    hard_stop: list
    wall_time_s: float
    actuated: list = ()               # ActuatedPoint of the fully actuated family
    fraction: Fraction | None = None


def _verified_line(name, out) -> str:
    """'k of n points verified (its wall time)' for a family's result."""
    if name == ACTUATED:
        return (f"{sum(p.verified for p in out)} of {len(out)} points verified "
                f"({sum(p.wall_time_s for p in out):.0f} s)")
    ok = sum(p.success and p.verified for p in out.points)
    return f"{ok} of {len(out.points)} points verified ({out.wall_time_s:.0f} s)"


def _as_finished(ex, tasks, report) -> dict:
    """Run the (name, task) pairs on ``ex``; {name: result}, each reported as it finishes
    (``report(name, result, how many are done)``), so a long run shows its progress family
    by family. On an error or Ctrl-C the tasks not yet finished are cancelled, as the
    executors' ``map`` does (a Dask cluster would otherwise run them on)."""
    from .executor import wait_first
    futures = {ex.submit(_front_task, (name, task)): name for name, task in tasks}
    done: dict = {}
    pending = list(futures)
    try:
        while pending:
            for f in wait_first(pending):
                pending.remove(f)
                done[futures[f]] = f.result()
                report(futures[f], done[futures[f]], len(done))
    finally:
        for f in pending:
            f.cancel()
    return done


def all_fronts(reference: Problem, options: SolveOptions | None = None, points: int = 10,
               thetas=None, progress=None, executor=None) -> Families:
    """Every family's front and the hard-stop family. The fronts are independent of each other,
    and so are the hard-stop points: they run as tasks on ``executor`` (default: local
    processes on all cores; a Dask cluster with ``codesign.executor.executor_from``)."""
    from .executor import local_executor
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    options = options or SolveOptions()
    N = options.steps_per_cycle
    thetas = np.linspace(0, -90, 19) if thetas is None else thetas
    ref = hard_stop_family(reference, [-45.0], N)[0]
    if not (ref.success and ref.converged):
        raise RuntimeError(f"the hard-stop reference design did not reach a limit cycle: "
                           f"{ref.message}")
    say(f"reference (hard stop, θ_low = −45°): {ref.cycle_displacement_cm:.4f} cm/cycle, "
        f"⟨T²⟩ {ref.torque_cost_N2cm2:.5g} N²·cm²")
    budgets = ref.torque_cost_N2cm2 * np.geomspace(*ACTUATED_SPAN, max(points - 1, 1))
    tasks = [(fam, (reference, fam, options, points)) for fam in FAMILIES] + [
        (ACTUATED, (reference, tuple(budgets), N))]
    with local_executor(executor, tasks=len(tasks)) as ex:
        say(f"fronts of {', '.join(FAMILIES)} ({points} points each) and the {ACTUATED} limb "
            f"({len(budgets)} budgets and its maximum): one task per family")
        done = _as_finished(ex, tasks, lambda name, out, n: say(
            f"  [{name}] {_verified_line(name, out)}; {n} of {len(tasks)} families done, "
            f"{time.perf_counter() - t0:.0f} s since the start"))
        fronts = {fam: done[fam] for fam in FAMILIES}
        actuated = done[ACTUATED]
        say(f"hard-stop family: {len(thetas)} θ_low values by simulation")
        hs = hard_stop_family(reference, thetas, N, executor=ex)
    frac, actuated = _fraction(reference, fronts, actuated, N, say)
    return Families(ref.cycle_displacement_cm, ref.torque_cost_N2cm2, fronts, hs,
                    time.perf_counter() - t0, tuple(actuated), frac)


def _fraction(reference, fronts, actuated, N, say):
    """The best compliant design against the fully actuated limb at its torque cost (solved
    from the straight limb and from the splines of the two front points nearest in cost), and
    the fully actuated points with any that motion beats solved again from it:
    (Fraction or None, points)."""
    from .actuated import ActuatedCycle, best_within, displacement_at, undominate
    best = None
    for fam, front in fronts.items():
        for p in front.points:
            if p.success and p.verified and (best is None or p.cycle_displacement_cm >
                                             best[1].cycle_displacement_cm):
                best = (fam, p)
    if best is None:
        return None, actuated
    fam, p = best
    near = sorted((a for a in actuated if a.success),      # the nearest two front points
                  key=lambda a: abs(a.torque_cost_N2cm2 - p.torque_cost_N2cm2))[:2]
    say(f"fully actuated at the best compliant design's ⟨T²⟩ {p.torque_cost_N2cm2:.5g} N²·cm²")
    # one cycle for the fraction's solves and the re-solves below (its solver built once)
    cyc = ActuatedCycle(reference.replace(**{"mechanism.actuation": "all"}), N)
    act = displacement_at(cyc, p.torque_cost_N2cm2, starts=[a.knots_deg for a in near])
    # a verified front point within that cost is a fully actuated motion there too: the
    # fraction is measured against the best motion seen, not only the last solve's
    seen = best_within(actuated, p.torque_cost_N2cm2,
                       above=-np.inf if act is None else act.cycle_displacement_cm)
    if seen is not None:
        act = seen
        say(f"  a front point within that cost is better: {act.cycle_displacement_cm:.4f} cm")
    if act is None:
        say("  no fully actuated solve converged at that cost")
        return None, actuated
    frac = Fraction(fam, p.cycle_displacement_cm, p.torque_cost_N2cm2, act.cycle_displacement_cm,
                    act.verified, p.cycle_displacement_cm / act.cycle_displacement_cm)
    say("  " + frac.sentence())
    # a front point of larger budget that this motion beats is solved again from it
    return frac, undominate(cyc, actuated, extra=[act], say=say)


def families_figure(fam: Families, title: str = ""):
    import matplotlib.pyplot as plt
    from matplotlib.colors import LinearSegmentedColormap
    fig, ax = plt.subplots(figsize=(9.0, 6.0))
    rx, rt = fam.reference_cm, fam.reference_N2cm2
    # viridis without its pale-yellow end, which vanishes on white
    hs_cmap = LinearSegmentedColormap.from_list(
        "viridis_dark", plt.get_cmap("viridis")(np.linspace(0.0, 0.8, 256)))
    colors = {"joint-wise asymmetric": "C0", "uniform asymmetric": "C1", "symmetric": "C2"}
    for name, front in fam.fronts.items():
        dx, t2, ok, nd = front.arrays()
        c = colors[name]
        order = np.argsort(t2[nd])
        nvar = max((len(p.design) for p in front.points), default=0)
        ax.plot(t2[nd][order] / rt, dx[nd][order] / rx, "-o", color=c, ms=5,
                label=f"{name} ({nvar} variable{'s' if nvar != 1 else ''}), IPOPT")
        dom = ok & ~nd
        if dom.any():
            ax.plot(t2[dom] / rt, dx[dom] / rx, "o", mfc="none", color=c, ms=6)
        bad = ~ok & np.isfinite(dx) & np.isfinite(t2)
        if bad.any():
            ax.plot(t2[bad] / rt, dx[bad] / rx, "x", color="red", ms=8, mew=2)
    act = sorted((p for p in fam.actuated                # failed points too: as crosses
                  if np.isfinite(p.cycle_displacement_cm) and np.isfinite(p.torque_cost_N2cm2)),
                 key=lambda p: p.torque_cost_N2cm2)
    if act:
        good = [p for p in act if p.verified]
        ax.plot([p.torque_cost_N2cm2 / rt for p in good],
                [p.cycle_displacement_cm / rx for p in good], "-^", color="C4", ms=6,
                label="fully actuated (every joint driven, cost ⟨ΣT²⟩), IPOPT")
        bad = [p for p in act if not p.verified]
        if bad:
            ax.plot([p.torque_cost_N2cm2 / rt for p in bad],
                    [p.cycle_displacement_cm / rx for p in bad], "x", color="red", ms=8, mew=2)
    if fam.fraction is not None:
        f = fam.fraction
        x = f.torque_cost_N2cm2 / rt
        ax.plot([x] * 2, [f.compliant_cm / rx, f.actuated_cm / rx], ":", color="0.3")
        ax.plot([x], [f.actuated_cm / rx], "^", mfc="none", mec="C4", mew=1.5, ms=8,
                label="fully actuated at the best compliant design's ⟨T²⟩")
        ax.annotate(f"best compliant: at most {f.fraction:.0%}\nof fully actuated at equal "
                    f"torque cost" + ("" if f.actuated_verified else
                                      "\n(that fully actuated solve NOT verified)"),
                    (x, 0.5 * (f.compliant_cm + f.actuated_cm) / rx),
                    xytext=(6, 0), textcoords="offset points", fontsize=8, va="center")
    hs = [p for p in fam.hard_stop if p.success and p.converged]
    if hs:
        sc = ax.scatter([p.torque_cost_N2cm2 / rt for p in hs],
                        [p.cycle_displacement_cm / rx for p in hs],
                        c=[p.theta_low_deg for p in hs], cmap=hs_cmap, marker="s", s=34,
                        edgecolors="k", linewidths=0.4,
                        label="hard stop, θ_low swept (simulation)", zorder=3)
        fig.colorbar(sc, ax=ax, label="hard-stop θ_low [deg]")
    bad_hs = [p for p in fam.hard_stop if not (p.success and p.converged)]
    for p in bad_hs:
        if np.isfinite(p.cycle_displacement_cm):
            ax.plot(p.torque_cost_N2cm2 / rt, p.cycle_displacement_cm / rx, "x", color="red")
    ax.plot([1], [1], "*", mfc="none", mec="k", mew=1.5, ms=18, zorder=4,
            label="reference: hard stop θ_low = −45° (its square inside)")
    ax.plot([1.09], [1.16], "D", mfc="none", mec="C3", mew=1.5, ms=9,
            label="paper: best flexible, k− = 100 (1.16 at 1.09)")
    ax.plot([1.42], [1.15], "s", mfc="none", mec="C3", mew=1.5, ms=10,
            label="paper: best hard stop (1.15 at 1.42)")
    ax.plot([], [], "o", mfc="none", color="0.3", ms=6,
            label="hollow: verified but dominated by another point")
    ax.plot([], [], "x", color="red", mew=2, label="failed or not verified")
    ax.set_xlabel("torque cost ⟨T²⟩ / ⟨T²⟩_ref  [–]")
    ax.set_ylabel("displacement per cycle Δx / Δx_ref  [–]")
    ax.set_title(title or f"Pareto fronts, normalised by the hard-stop design "
                          f"(Δx_ref = {rx:.3f} cm, ⟨T²⟩_ref = {rt:.4g} N²·cm²)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    fig.tight_layout()
    return fig


def pareto_figure(front: ParetoFront, title: str = ""):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    dx, t2, ok, nd = front.arrays()
    order = np.argsort(t2[nd])
    ax.plot(t2[nd][order], dx[nd][order], "-o", color="C0", label="non-dominated, verified")
    dom = ok & ~nd
    if dom.any():
        ax.plot(t2[dom], dx[dom], "o", mfc="none", color="C0", label="dominated, verified")
    bad = ~ok
    if bad.any():
        ax.plot(t2[bad], dx[bad], "x", color="red", ms=8, mew=2, label="failed or not verified")
    for r, marker in zip(front.references, ("*", "D")):
        if r["cycle_displacement_cm"] is not None and np.isfinite(r["cycle_displacement_cm"]):
            ax.plot([r["torque_cost_N2cm2"]], [r["cycle_displacement_cm"]], marker,
                    ms=13 if marker == "*" else 8, mfc="none", mec="k", mew=1.3,
                    label=r["label"] + ("" if r["converged"] else ", limit cycle NOT converged"))
    ax.set_xlabel("torque cost ⟨T²⟩ [N²·cm²]")
    ax.set_ylabel("displacement per cycle Δx [cm/cycle]")
    ax.set_title(title or f"{front.name}: free {', '.join(front.free)}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
