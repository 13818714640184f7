"""Co-design of one periodic cycle: the façade :func:`solve`.

Stages (each in its own module): the design space (:mod:`.design`) and the cycle equations
(:mod:`.cycle`); for each start, the feasible-path IPOPT over the design (:mod:`.feasible_path`);
the best start polished by the joint NLP over cycle and design (:mod:`.joint`), whose IPOPT
status is the status reported; re-simulation (:mod:`.verify`). The objective is a registry entry
(:mod:`.objectives`) and the settings a frozen :class:`SolveOptions` (:mod:`.options`).

What diverges, and why this shape (measured on the reference problem, N = 400): a single
full-space IPOPT solve from the simulator's cycle diverges unscaled (`Diverging_Iterates`, Δx →
6e29 with 4 free k−) and, scaled and bounded, takes 80–500+ iterations depending on the start;
the feasible path converges in 5–50 and hands the joint NLP a point at which it stops in 0–1.
The landscape has several local optima (8 free stiffnesses: 6.03, 5.93, 5.11, 4.98 and 4.81
cm/cycle among others, from different starts), hence ``multistart``: further seeded
Latin-hypercube starting designs.

Screening: a start's search costs about the same wherever it ends, and only the basin it falls
into matters to the global search. So the further starts run their feasible-path searches on
``screen_steps_per_cycle`` (default 200) when that grid is coarser than the solve's, and only
the ``screen_keep`` best distinct optima they reach start searches on the solve's grid, beside
the problem's own design (never screened, nor are given starts). Measured, 8 free stiffnesses,
N = 400: 73.4 s against 141.8 s with every start on 400 steps, the same answer (docs/CODESIGN.md,
benchmarks/bench_global.py). Only designs evaluated on the solve's grid count as "seen".
"""
from __future__ import annotations

import math
import time

import numpy as np

from .. import interrupt
from ..cache import DEFAULT
from ..executor import SerialExecutor, local_executor
from ..results import provenance
from ..simulate import Trajectory, limit_cycle
from ..validate import ProblemError
from . import feasible_path, joint
from .cycle import CycleEquations
from .design import DesignSpace
from .options import SolveOptions
from .result import CycleSolution, WarmStart
from .verify import verify

SUCCESS = ("Solve_Succeeded",)
# a given start this close (scaled, max norm) to an earlier given one repeats it (the same run;
# the problem's own design and a warm start are started otherwise, so they never count)
SAME_START_TOL = 1e-9
VIOL_TOL = 1e-6      # scaled constraint violation treated as none (the joint NLP's tol is 1e-8)


def solve(problem, options: SolveOptions | None = None, *, warm_start: WarmStart | None = None,
          starts=(), progress=None, executor=None, cache=None) -> CycleSolution:
    """Co-design ``problem``: choose ``options.free`` and the periodic cycle for the objective.

    The problem's own design is the first start; ``options.multistart`` seeded Latin-hypercube
    designs follow, then ``starts`` (designs as ``{name: value}`` in field units, e.g. another
    solution's ``design``; one that repeats an earlier given start is not run twice). The best
    start's optimum is polished by the joint NLP. A solve never passes off a design worse than
    one it has evaluated (a start, or another start's optimum):
    if the polished design is worse than the best seen by more than 1e-7 of the scaled
    objective (the joint NLP's tolerance is 1e-8), ``success`` is False and the status
    ``worse_than_seen`` names that design.

    warm_start : a :class:`WarmStart` of an earlier solve with the same free variables and grid
        (``sol.warm_start`` or ``WarmStart.load(dir)``): its design, cycle and design-bound
        multipliers start the feasible path (IPOPT warm-start options), with no multistart.
    progress(msg) : called with one-line progress messages.
    executor : runs the further starts (``map``); default: local processes on all cores
        (``codesign.executor.SerialExecutor()`` for this process, in turn).
    cache : where built functions live (default :data:`codesign.cache.DEFAULT`).
    """
    t0 = time.perf_counter()
    options = options or SolveOptions()
    if not options.free:
        raise ProblemError("codesign.free: nothing to choose; pass --free design.k_minus (or "
                           "SolveOptions(free=(...)), or codesign.free in the problem file)")
    say = progress or (lambda msg: None)
    from ..simulate import _check_proximal
    _check_proximal(problem)
    space = DesignSpace.from_problem(problem, options)
    eq = CycleEquations(problem, space, options.steps_per_cycle, cache)
    init = _initial(problem, options, space, eq, warm_start, say)
    if isinstance(init, str):
        return _failure(problem, options, space, eq, "initial_simulation_failed", init, t0)
    w_init, d_user, F0, red_warm, all_starts = init
    for st in starts:
        d = np.clip(space.scaled([st[n] for n in space.names]), 0, 1)
        if any(np.max(np.abs(d - e)) <= SAME_START_TOL for e, lab in all_starts
               if lab == "given"):
            say("a given start repeats an earlier given start: not run twice")
            continue
        all_starts.append((d, "given"))
    red = feasible_path.FeasiblePath(eq, w_init, problem)
    F_start = red.eval(d_user)[0]
    if not np.all(np.isfinite(F_start)):
        return _failure(problem, options, space, eq, "initial_cycle_failed",
                        f"the periodic cycle of the starting design did not solve, or lies outside "
                        f"the joint NLP's bounds (|q| <= fold limit "
                        f"{problem.mechanism.fold_limit_deg:g} + 10 deg, |body speed| <= 2x tip "
                        f"speed, joint rates <= 12x the stroke rate)", t0)
    F0 = F_start if F0 is None else F0
    ctx = _Context(problem, options, eq, F0, cache)
    results, screened = _run_starts(ctx, red, all_starts, red_warm, say, executor, w_init)
    best = min(results, key=ctx.rank)
    if best["w"] is None:
        return _failure(problem, options, space, eq, "reduced_failed",
                        "no start reached a solvable periodic cycle", t0)
    out = _polish(ctx, best, say)
    seen = min(results + [r["seed"] for r in results], key=ctx.rank)
    return _solution(ctx, out, best, seen, results, t0, screened)


class _Context:
    """What every stage of one solve shares: problem, options, equations, scales, bound."""

    def __init__(self, problem, options, eq, F0, cache=None):
        self.problem, self.options, self.eq, self.cache = problem, options, eq, cache
        self.objective = options.objective_entry
        self.F0 = np.asarray(F0, float)
        self.scales = np.array([1.0 / max(abs(F0[0]), 0.1), 1.0 / max(abs(F0[1]), 1.0)])
        v = options.bound_value
        self.bound = None if v is None else float(self.objective.bound(v, self.scales))

    def rank(self, r) -> float:
        """Scaled objective plus a heavy penalty on constraint violation beyond VIOL_TOL (lower
        is better; a violation within IPOPT's tolerances does not count)."""
        if r["w"] is None or not np.all(np.isfinite(r["F"])):
            return math.inf
        f, viol = self.objective.value(r["F"], self.scales, self.bound)
        return f + 1e3 * max(0.0, viol - VIOL_TOL) + 1e3 * max(0.0, self.stroke_violation(
            r.get("d")) - VIOL_TOL) + 1e3 * max(0.0, self.torque_violation(r) - VIOL_TOL)

    def torque_violation(self, r) -> float:
        """How far the cycle's torque exceeds ``stroke.max_torque_Ncm`` at its worst grid point,
        relative to the limit (0 without a limit): the feasible path does not hold the limit,
        so its optima may break it, and a design that breaks it is no better than any."""
        t_max = self.eq.problem.stroke.max_torque_Ncm
        if t_max is None or r.get("d") is None:
            return 0.0
        T = self.eq.residual(r["w"], r["d"])[1]
        return float(max(0.0, np.max(np.abs(T)) / t_max - 1.0))

    def stroke_violation(self, d) -> float:
        """How far design d's stroke leaves its range [rad] or rate limit [rad/s] at the worst
        grid point (0 when no knot is free or it stays inside)."""
        lin = self.eq.stroke_rows
        if lin is None or d is None:
            return 0.0
        g = lin[0] @ np.asarray(d, float)
        return float(max(0.0, np.max(lin[1] - g), np.max(g - lin[2])))


def _initial(problem, options, space, eq, warm_start, say):
    """(w_init, d_user, F0 or None, feasible-path warm multipliers, starts) or a failure text."""
    N = eq.N
    if warm_start is not None:
        warm_start.check_fits(space.names, N, eq.layout.size)
        d_user = np.clip(np.asarray(warm_start.d, float), 0, 1)
        lx, lg = np.asarray(warm_start.lam_x, float), np.asarray(warm_start.lam_g, float)
        constrained = options.objective_entry.constrained
        lg_c = lg[-1:] if (constrained and lg.size > eq.n_eq) else np.zeros(1)
        lxd = lx[eq.layout.size:eq.layout.size + space.size]     # design-bound multipliers
        red_warm = (lxd, lg_c if constrained else None) if lxd.size == space.size else None
        say("warm start: the saved design, cycle and multipliers start the feasible-path phase")
        return np.asarray(warm_start.w, float), d_user, np.asarray(warm_start.F0), red_warm, \
            [(d_user, "warm start")]
    d_user = space.start(problem)
    say(f"limit cycle of the starting design ({N} steps/cycle)")
    lc = limit_cycle(problem, steps_per_cycle=N, p=space.p_of(d_user), max_cycles=300, tol=1e-8)
    if not lc.last.success:
        return lc.message
    starts = [(d_user, "start")] + [(d, "multistart") for d in _lhs(
        options.multistart, space.size, np.random.default_rng(options.seed))]
    return eq.guess_from_trajectory(lc.last.trajectory), d_user, None, None, starts


def _lhs(n: int, nd: int, rng) -> list:
    """n seeded Latin-hypercube points in [0, 1]^nd."""
    if not n:
        return []
    u = (rng.permuted(np.tile(np.arange(n), (nd, 1)), axis=1).T + rng.uniform(size=(n, nd))) / n
    return list(u)


def _one_start(ctx: _Context, red, d_start, warm, label) -> dict:
    """The feasible path from d_start; its result, and under ``seed`` the start itself (so the
    best design evaluated can be chosen even where IPOPT ended worse)."""
    red.fallbacks = red.fallback_cycles = 0          # the fallback budget is per start
    F0, g0, lam0, w0 = red.eval(np.asarray(d_start, float))
    seed = dict(d=np.asarray(d_start, float), F=F0, grad=g0, lam=lam0, w=w0,
                mu=np.zeros(int(ctx.objective.constrained)), status="start", iters=0, hist={},
                label=f"{label} (its starting design)", start=ctx.eq.space.as_dict(d_start))
    d_opt, st, mu, lam_lin = feasible_path.run(ctx.eq, red, ctx.objective, d_start, ctx.scales,
                                      ctx.bound, dict(ctx.options.ipopt), warm=warm,
                                      cache=ctx.cache)
    F, grad, lam, w = red.eval(d_opt)
    return dict(d=d_opt, F=F, grad=grad, lam=lam, w=w, mu=mu,
                lam_lin=lam_lin,
                status=st["return_status"],
                iters=st["iter_count"], hist=st.get("iterations", {}), label=label,
                start=ctx.eq.space.as_dict(d_start), fallbacks=red.fallbacks,
                fallback_cycles=red.fallback_cycles, seed=seed)


def _start_task(args) -> dict:
    """One multistart start in a worker: rebuild (cached per process) and run the feasible path
    on ``options.steps_per_cycle``; the result carries its rank there."""
    problem, options, F0, w_init, d_start, label = args
    space = DesignSpace.from_problem(problem, options)
    eq = CycleEquations(problem, space, options.steps_per_cycle)
    ctx = _Context(problem, options, eq, F0)
    out = _one_start(ctx, feasible_path.FeasiblePath(eq, w_init, problem), d_start, None, label)
    out["rank"] = ctx.rank(out)
    return out


def _screen_steps(options, starts) -> int | None:
    """The screening grid when the multistart is screened (module docstring), else None."""
    n = options.screen_steps_per_cycle
    lhs = sum(1 for _, label in starts if label == "multistart")
    if n is None or n >= options.steps_per_cycle or lhs <= options.screen_keep:
        return None
    return n


def _map(ctx, tasks, executor, say, what):
    """Run start tasks: in this process when serial, else on the executor. Either way each
    start runs as :func:`_start_task`, from a fresh FeasiblePath: a start's path depends on the
    cycles its trial designs are solved from, and sharing one FeasiblePath (its anchors) across
    serial starts made a serial atlas differ from a parallel one (a seed's answer in its last
    bits, then a neighbour's optimum by 5e-5: measured)."""
    if not tasks:
        return []
    if isinstance(executor, SerialExecutor):
        out = []
        for i, t in enumerate(tasks):
            say(f"{what} {i + 1}/{len(tasks)} ({t[-1]})")
            out.append(_start_task(t))
        return out
    say(f"{what}: {len(tasks)} on {'the executor' if executor else 'local processes'}")
    with local_executor(executor, tasks=len(tasks)) as ex:
        return list(ex.map(_start_task, tasks))


def _run_starts(ctx, red, starts, red_warm, say, executor, w_init) -> tuple:
    """(results on the solve's grid, screening results on the coarse grid or [])."""
    results = []
    say(f"start 1/{len(starts)}: feasible-path IPOPT over {ctx.eq.space.size} variables")
    results.append(_one_start(ctx, red, starts[0][0], red_warm, starts[0][1]))
    rest, screened = starts[1:], []
    n_screen = _screen_steps(ctx.options, rest)
    if n_screen is not None:
        lhs = [ds for ds, label in rest if label == "multistart"]
        rest = [(ds, label) for ds, label in rest if label != "multistart"]
        out = _screen(ctx, lhs, n_screen, executor, say)
        if out is None:
            rest = [(ds, "multistart") for ds in lhs] + rest
        else:
            screened, picked = out
            rest = [(r["d"], f"multistart {i + 1} (from its {n_screen}-step optimum)")
                    for i, r in picked] + rest
    tasks = [(ctx.problem, ctx.options, ctx.F0, w_init, ds, label) for ds, label in rest]
    results.extend(_map(ctx, tasks, executor, say, f"starts on {ctx.eq.N} steps"))
    for i, r in enumerate(results):
        say(f"start {i + 1} ({r['label']}): {r['status']} after {r['iters']} iterations, "
            f"Δx {r['F'][0]:.4f} cm, ⟨T²⟩ {r['F'][1]:.5g} N²·cm²")
    return results, screened


def _screen(ctx, lhs, n_screen, executor, say) -> tuple | None:
    """The multistart's starts searched on ``n_screen`` steps per cycle; (their results, the
    ``screen_keep`` best distinct optima as (start index, result)), or None when the starting
    design's cycle does not simulate on that grid (then every start runs on the solve's)."""
    problem, options = ctx.problem, ctx.options.replace(steps_per_cycle=n_screen)
    space = ctx.eq.space
    d_user = space.start(problem)
    lc = limit_cycle(problem, steps_per_cycle=n_screen, p=space.p_of(d_user), max_cycles=300,
                     tol=1e-8)
    if not lc.last.success:
        say(f"no screening: the starting design's {n_screen}-step cycle did not simulate")
        return None
    w_c = CycleEquations(problem, space, n_screen, ctx.cache).guess_from_trajectory(
        lc.last.trajectory)
    tasks = [(problem, options, ctx.F0, w_c, d, f"multistart {i + 1}")
             for i, d in enumerate(lhs)]
    screened = _map(ctx, tasks, executor, say, f"screening on {n_screen} steps")
    picked: list = []
    for i in sorted(range(len(screened)), key=lambda i: screened[i]["rank"]):
        if len(picked) == options.screen_keep or not np.isfinite(screened[i]["rank"]):
            break
        if all(np.max(np.abs(screened[i]["d"] - r["d"])) >= DISTINCT_TOL for _, r in picked):
            picked.append((i, screened[i]))
    for i, r in enumerate(screened):
        r["refined"] = any(j == i for j, _ in picked)
    for i, r in enumerate(screened):
        say(f"screen {i + 1}: {r['status']} after {r['iters']} iterations, Δx {r['F'][0]:.4f} "
            f"cm, ⟨T²⟩ {r['F'][1]:.5g} N²·cm² on {n_screen} steps"
            f"{' — refined' if r['refined'] else ''}")
    return screened, picked


def _polish(ctx: _Context, best: dict, say) -> dict:
    """The joint NLP from the best start, with multipliers from its adjoints."""
    eq = ctx.eq
    ipopt_opts = dict(ctx.options.ipopt)
    key = joint.joint_key(eq, ctx.problem, ctx.objective, ipopt_opts)
    nlp = (ctx.cache or DEFAULT).get(key, lambda: joint.build_joint(eq, ctx.objective,
                                                                    ipopt_opts))
    mu = best["mu"] if ctx.objective.constrained else None
    c = ctx.objective.multipliers(best["F"], ctx.scales, ctx.bound or 0.0,
                                  float(mu[0]) if mu is not None and len(mu) else 0.0)
    lam_g0, lam_x0 = joint.initial_multipliers(nlp, eq, c, best["lam"], best["grad"], mu,
                                               best.get("lam_lin"))
    say("simultaneous IPOPT on the joint NLP (exact Hessian)")
    w, d, st, lam_g, lam_x = joint.solve_joint(nlp, eq, best["w"], best["d"], ctx.scales,
                                               ctx.bound, lam_g0, lam_x0)
    interrupt.check()
    _, T = eq.residual(w, d)
    dx, T2 = eq.figures(w, T, d)
    say(f"joint NLP: {st['return_status']} after {st['iter_count']} iterations; verifying")
    ver = verify(eq.space.with_stroke(ctx.problem, d), eq, w, d, dx, T2,
                 ctx.options.verify_rel_tol,
                 ctx.options.verify_floor_cm, ctx.options.halving_rel_tol)
    return dict(w=w, d=d, T=T, dx=dx, T2=T2, stats=st, lam_g=lam_g, lam_x=lam_x, ver=ver)


CONSTRAINT_TEXT = {"torque_budget_N2cm2": ("⟨T²⟩ ≤", "N²·cm²", 1, "the least ⟨T²⟩ reached"),
                   "min_displacement_cm": ("Δx ≥", "cm/cycle", 0, "the largest Δx reached")}


def _unmet(ctx: _Context, results: list) -> str:
    """The constraint in numbers, when no start met it: what was asked and the closest reached."""
    opt = ctx.objective.bound_option
    if opt is None:
        return ""
    rel, unit, i, what = CONSTRAINT_TEXT[opt]
    F = [r["F"] for r in results + [r["seed"] for r in results] if np.all(np.isfinite(r["F"]))]
    if not F:
        return ""
    best = min(f[1] for f in F) if i == 1 else max(f[0] for f in F)
    return (f"The constraint {rel} {ctx.options.bound_value:g} {unit} was not met: "
            f"{what} by any start is {best:.6g} {unit}. ")


def _message(status: str, ver, unmet: str = "") -> str:
    if status not in SUCCESS:
        return (f"IPOPT did not converge on the joint NLP ({status}): not an optimum. {unmet}"
                f"Re-simulation of the design it stopped at: {ver.message}")
    if not ver.verified:
        return f"IPOPT converged but the design is {ver.message}"
    return f"optimal and verified: {ver.message}"


def cycle_trajectory(eq: CycleEquations, w, d, T) -> Trajectory:
    """The NLP's cycle as a :class:`Trajectory` (t_0..t_N; torque[0] and v[0] undefined)."""
    Y, V = eq.layout.Y(w), eq.layout.Vs(w) * eq.vscale
    return Trajectory(t=eq.times(d), x=Y[:, 0], q=Y[:, 1:], phi1=eq.inputs(d).phi,
                      torque=np.r_[np.nan, T],
                      v=np.vstack([np.full(Y.shape[1], np.nan), V]))


DISTINCT_TOL = 1e-3   # scaled designs closer than this (max norm) are one optimum


def distinct_optima(ctx: _Context, results: list, tol: float = DISTINCT_TOL) -> list:
    """The distinct local optima the starts reached (scaled designs within ``tol``, the same
    figures to 1e-6 relative), best first, each with how many starts reached it."""
    found: list = []
    for r in sorted((r for r in results if np.isfinite(ctx.rank(r))), key=ctx.rank):
        for o in found:
            if np.max(np.abs(o["d"] - r["d"])) < tol and np.allclose(o["F"], r["F"], rtol=1e-6):
                o["starts"] += 1
                break
        else:
            found.append({"d": r["d"], "F": r["F"], "starts": 1})
    return [{"design": ctx.eq.space.as_dict(o["d"]), "cycle_displacement_cm": float(o["F"][0]),
             "torque_cost_N2cm2": float(o["F"][1]), "starts": o["starts"]} for o in found]


SEEN_RTOL = 1e-7     # "worse than seen" beyond this share of the scaled objective


def _seen_check(ctx: _Context, out: dict, seen: dict):
    """(status, message) when the polished design is worse than the best design evaluated."""
    final = ctx.rank({"w": out["w"], "d": out.get("d"), "F": np.array([out["dx"], out["T2"]])})
    best = ctx.rank(seen)
    if final <= best + SEEN_RTOL * max(1.0, abs(best)):
        return None
    return ("worse_than_seen",
            f"the joint NLP ended at scaled objective {final:.9g}, worse than {best:.9g} of "
            f"{seen['label']} (Δx {seen['F'][0]:.6g} cm, ⟨T²⟩ {seen['F'][1]:.6g} N²·cm²) at "
            f"{ctx.eq.space.as_dict(seen['d'])}: not an optimum")


def _solution(ctx: _Context, out: dict, best: dict, seen: dict, results: list,
              t0, screened=()) -> CycleSolution:
    eq, space, st = ctx.eq, ctx.eq.space, out["stats"]
    status = st["return_status"]
    red_iters = sum(r["iters"] for r in results)
    starts = [{"from": r["label"], "start": r["start"], "design": space.as_dict(r["d"]),
               "start_cycle_displacement_cm": float(r["seed"]["F"][0]),
               "start_torque_cost_N2cm2": float(r["seed"]["F"][1]),
               "cycle_displacement_cm": float(r["F"][0]), "torque_cost_N2cm2": float(r["F"][1]),
               "status": r["status"], "iterations": r["iters"],
               "simulator_fallbacks": r["fallbacks"], "fallback_cycles": r["fallback_cycles"],
               "won": r is best} for r in results]
    screen_n = ctx.options.screen_steps_per_cycle
    screening = [{"from": r["label"], "start": r["start"], "design": space.as_dict(r["d"]),
                  "steps_per_cycle": screen_n, "cycle_displacement_cm": float(r["F"][0]),
                  "torque_cost_N2cm2": float(r["F"][1]), "status": r["status"],
                  "iterations": r["iters"], "simulator_fallbacks": r["fallbacks"],
                  "fallback_cycles": r["fallback_cycles"], "refined": r["refined"]}
                 for r in screened]
    screen_iters = sum(r["iters"] for r in screened)
    viol = ctx.objective.value([out["dx"], out["T2"]], ctx.scales, ctx.bound)[1]
    unmet = _unmet(ctx, results) if viol > VIOL_TOL or "Infeasible" in status else ""
    message = _message(status, out["ver"], unmet)
    worse = _seen_check(ctx, out, seen)
    if worse is not None:
        status, message = worse[0], worse[1] + f". {message}"
    history = {k: [float(x) for x in v] for k, v in best["hist"].items()
               if k in ("obj", "inf_pr", "inf_du")}
    ws = WarmStart(space.names, eq.N, out["w"], out["d"], out["lam_g"], out["lam_x"],
                   tuple(map(float, ctx.F0)))
    return CycleSolution(
        success=status in SUCCESS and out["ver"].verified, status=status,
        message=message, verified=out["ver"].verified,
        design=space.as_dict(out["d"]), design_full=design_full(ctx.problem, space, out["d"]),
        cycle_displacement_cm=out["dx"], torque_cost_N2cm2=out["T2"],
        objective=ctx.objective.name, verification=out["ver"],
        iterations={"reduced": int(red_iters), "polish": int(st["iter_count"]),
                    "screening": int(screen_iters),
                    "total": int(red_iters + st["iter_count"] + screen_iters)},
        wall_time_s=time.perf_counter() - t0, steps_per_cycle=eq.N, history=history,
        starts=tuple(starts), optima=tuple(distinct_optima(ctx, results)),
        screening=tuple(screening),
        trajectory=cycle_trajectory(eq, out["w"], out["d"], out["T"]),
        warm_start=ws, problem=ctx.problem, options=ctx.options, provenance=provenance())


def design_full(problem, space: DesignSpace, d) -> dict:
    """Every per-joint design field as used (free values put in, tied fields followed)."""
    pr = problem.replace(**{k: v for k, v in space.overrides(d).items()
                            if k.startswith("design.")})    # the stroke: in ``design``
    return {k: list(pr.joint_values(k)) for k in ("k_plus", "k_minus", "theta_low_deg",
                                                  "damping")}


def _failure(problem, options, space, eq, status, message, t0) -> CycleSolution:
    nan = math.nan
    return CycleSolution(False, status, message, False, {}, {}, nan, nan,
                         options.objective_entry.name, None,
                         {"reduced": 0, "polish": 0, "screening": 0, "total": 0},
                         time.perf_counter() - t0,
                         eq.N, {}, tuple(), problem=problem, options=options,
                         provenance=provenance())
