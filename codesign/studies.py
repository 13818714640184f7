"""The paper's simulation studies, one function each: ``codesign study NAME [--quick]``.

Each study returns a :class:`StudyOutput` — files (CSV, PNG) and a markdown summary that states
the paper's claim beside our result — which the CLI writes under ``results/NAME/``. ``quick``
uses coarse grids (the test suite runs them and checks the shape of each result). Sweeps run in
parallel over the cores with a progress bar (``codesign.sweep.run_many``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import results
from . import verdicts as V
from .problem import Problem
from .sweep import run_many


@dataclass
class StudyOutput:
    name: str
    files: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    markdown: str = ""
    checks: dict = field(default_factory=dict)   # shape checks: name → bool


def _fig(*a, **k):
    import matplotlib.pyplot as plt
    return plt.subplots(*a, **k)


QUICK_CHANGES = {
    "stiffness-sweep": "6 k values instead of 19",
    "torque-cost": "7 θ_low values (15° apart) instead of 19 (5° apart), 6 k− values instead "
                   "of 19",
    "body-drag": "6 k− values instead of 19, 5 drag values instead of 12",
    "drag-depth": "a 4 × 3 grid instead of 12 × 8; the optimal design from one start at 200 "
                  "steps/cycle",
    "media": "6 k− values instead of 19",
    "joint-wise": "single-start solves at 200 steps/cycle; DE with 3 generations of 8",
    "fabrication": "nothing (no grid)",
}


def _quick_line(name: str, quick: bool) -> str:
    return (f"\n*--quick: {QUICK_CHANGES[name]}; figures only, no verdicts (a coarse run must "
            f"not state what the full run may contradict).*\n" if quick else "")


def _grid_k(quick):
    if quick:
        return [10.0, 50.0, 100.0, 200.0, 350.0, 500.0]
    fine = list(np.arange(60.0, 141.0, 10.0))
    return sorted(set([10.0] + list(np.arange(50.0, 501.0, 50.0)) + fine))


def _col(rows, key):
    """A figure of every simulation, NaN where the simulation failed."""
    return np.array([r[key] if r["success"] else np.nan for r in rows], float)


def _nets(rows):
    return _col(rows, "net_displacement_cm")


def _status(rows) -> str:
    """The line every simulation study ends with: did all its simulations converge?"""
    bad = [r for r in rows if not r["success"]]
    if not bad:
        return (f"\nAll {len(rows)} simulations converged (no unrecovered step; "
                f"{sum(r['recovered_steps'] for r in rows)} recovered steps in all).\n")
    return (f"\n**{len(bad)} of {len(rows)} simulations FAILED** (drawn as gaps, NaN in the "
            f"CSV); first: {bad[0]['message']}\n")


# -------------------------------------------------------------------------------------------
def stiffness_sweep(ref: Problem, quick=False) -> StudyOutput:
    """Fig. 3d: net displacement over the first 10 cycles vs stiffness, symmetric and asymmetric."""
    ks = _grid_k(quick)
    cycles = 10
    sym = [ref.replace(**{"design.spring": "symmetric", "design.k_plus": k, "design.k_minus": k})
           for k in ks]
    asym = [ref.replace(**{"design.k_plus": 700.0, "design.k_minus": k}) for k in ks]
    rows = run_many(sym + asym, "stiffness sweep", cycles=cycles)
    rs, ra = rows[:len(ks)], rows[len(ks):]
    ns, na = _nets(rs), _nets(ra)
    steady_s = np.array([r["cycle_displacement_cm"][-1] if r["success"] else np.nan for r in rs])
    fig, ax = _fig(figsize=(6.5, 4.2))
    ax.plot(ks, na, "-o", color="C0", label="asymmetric: k+ = 700, k− swept")
    ax.plot(ks, ns, "-s", color="C1", label="symmetric: k+ = k−")
    ax.set_xlabel("swept stiffness k (k− or k+ = k−) [N·cm/rad]")
    ax.set_ylabel(f"net displacement over {cycles} cycles [cm]")
    ax.grid(alpha=0.3)
    ax.legend()
    i = int(np.nanargmax(na))
    interior = 0 < i < len(ks) - 1
    sym_zero = bool(np.all(np.abs(steady_s[np.array(ks) >= 100]) < 1e-6))
    csv = results.to_csv(["k_Ncm_rad", "asym_net_cm", "sym_net_cm", "sym_last_cycle_cm",
                          "asym_success", "sym_success"],
                         [[k, a, s, st, r1["success"], r2["success"]] for k, a, s, st, r1, r2
                          in zip(ks, na, ns, steady_s, ra, rs)])
    md = f"""## stiffness-sweep (paper Fig. 3d)
Net displacement over the first {cycles} cycles from the straight start, 400 steps/cycle.

{V.table([
    V.verdict("asymmetric has an interior optimum in k−",
              f"maximum {na[i]:.2f} cm at k− = {ks[i]:g} N·cm/rad",
              V.interior_maximum(ks, na, f"the k− range {ks[0]:g}–{ks[-1]:g} N·cm/rad"), quick),
    V.verdict("symmetric gives little or no net displacement",
              f"net over 10 cycles {np.nanmin(ns):.2f} to {np.nanmax(ns):.2f} cm; 10th-cycle Δx "
              f"{np.nanmax(np.abs(steady_s[np.array(ks) >= 100])):.1e} cm at most for k ≥ 100",
              V.holds(sym_zero, "10th-cycle |Δx| < 1e-6 cm at every k ≥ 100 N·cm/rad"), quick)])}
The symmetric net displacement is the start-up transient; its steady cycle is mirror-symmetric
(Δx per cycle < 1e-6 cm by the 10th cycle for k ≥ 100 N·cm/rad; k = 50 needs ~20 cycles). For softer symmetric springs the straight start
reaches a symmetry-broken cycle (docs/MODEL_NOTES.md).
"""
    md += _quick_line("stiffness-sweep", quick) + _status(rows)
    return StudyOutput("stiffness-sweep", {"stiffness_sweep.csv": csv,
                                           "stiffness_sweep.png": results.figure_png(fig)},
                       {"k": ks, "asymmetric_net_cm": na.tolist(), "symmetric_net_cm": ns.tolist(),
                        "asymmetric_best_k": ks[i]}, md,
                       {"asymmetric_interior_maximum": interior,
                        "symmetric_steady_zero": sym_zero})


# -------------------------------------------------------------------------------------------
def torque_cost(ref: Problem, quick=False) -> StudyOutput:
    """Fig. 7: 10-cycle displacement vs ⟨T²⟩, normalised by the hard stop at θ_low = −45°."""
    thetas = np.linspace(0, -90, 7 if quick else 19)
    ks = _grid_k(quick)
    hs = [ref.replace(**{"design.spring": "hard_stop", "design.theta_low_deg": float(t)})
          for t in thetas]
    fl = [ref.replace(**{"design.k_plus": 700.0, "design.k_minus": k}) for k in ks]
    refp = ref.replace(**{"design.spring": "hard_stop", "design.theta_low_deg": -45.0})
    rows = run_many([refp] + hs + fl, "torque-cost sims", cycles=10)
    r0, rh, rf = rows[0], rows[1:1 + len(thetas)], rows[1 + len(thetas):]
    if not r0["success"]:
        raise RuntimeError(f"torque-cost: the reference design's simulation failed: "
                           f"{r0['message']}")
    dx0, t0 = r0["net_displacement_cm"], r0["torque_cost_N2cm2"]
    hx = _nets(rh) / dx0
    ht = _col(rh, "torque_cost_N2cm2") / t0
    fx = _nets(rf) / dx0
    ft = _col(rf, "torque_cost_N2cm2") / t0
    fig, axs = _fig(1, 2, figsize=(11, 4.3))
    s1 = axs[0].scatter(ht, hx, c=thetas, cmap="viridis", edgecolors="k", linewidths=0.4)
    fig.colorbar(s1, ax=axs[0], label="θ_low [deg]")
    from matplotlib.colors import LogNorm
    s2 = axs[1].scatter(ft, fx, c=ks, cmap="plasma", norm=LogNorm(min(ks), max(ks)),
                        edgecolors="k", linewidths=0.4)
    fig.colorbar(s2, ax=axs[1], label="k− [N·cm/rad] (k+ = 700; log scale)")
    axs[0].plot([1.42], [1.15], "D", mfc="none", mec="C3", ms=9, mew=1.5,
                label="paper: best hard stop (1.15 at 1.42)")
    axs[1].plot([1.09], [1.16], "D", mfc="none", mec="C3", ms=9, mew=1.5,
                label="paper: best flexible, k− = 100 (1.16 at 1.09)")
    for ax, t in zip(axs, ("(a) hard stop, θ_low swept", "(b) flexible, k− swept")):
        ax.plot([1], [1], "k*", ms=12, zorder=1, label="reference: hard stop θ_low = −45°")
        ax.set_xlabel("⟨T²⟩ / ⟨T²⟩_ref [–]")
        ax.set_ylabel("Δx (10 cycles) / Δx_ref [–]")
        ax.set_title(t, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right", framealpha=0.9)
    ih, jf = int(np.nanargmax(hx)), int(np.nanargmax(fx))
    # flexible designs reaching the hard stop's best displacement: their least torque
    reach = fx >= hx[ih] - 1e-12
    best_flex_torque = float(ft[reach].min()) if reach.any() else np.nan
    md = f"""## torque-cost (paper Fig. 7)
Displacement and ⟨T²⟩ over the first 10 cycles, normalised by the hard-stop design θ_low = −45°
(Δx_ref = {dx0:.3f} cm, ⟨T²⟩_ref = {t0:.5g} N²·cm²).

{V.table([
    V.verdict("hard stop peaks near θ_low ≈ −30°",
              f"peak Δx/Δx_ref = {hx[ih]:.3f} at θ_low = {thetas[ih]:g}° (⟨T²⟩/ref {ht[ih]:.2f})",
              V.near(thetas[ih], -30.0, thetas, "°"), quick),
    V.verdict("flexible best at k− = 100 (Δx/Δx_ref ≈ 1.16 at ⟨T²⟩/ref ≈ 1.09)",
              f"best Δx/Δx_ref = {fx[jf]:.3f} at k− = {ks[jf]:g} (⟨T²⟩/ref {ft[jf]:.2f})",
              V.all_of(V.near(ks[jf], 100.0, ks, "N·cm/rad"),
                       V.ratio_within(fx[jf], 1.16, 0.10, "Δx/Δx_ref"),
                       V.ratio_within(ft[jf], 1.09, 0.10, "⟨T²⟩/ref")), quick),
    V.verdict("flexible reaches the hard stop's best with ~23 % less torque",
              f"the least ⟨T²⟩/ref of uniform-k− designs reaching Δx/ref {hx[ih]:.3f}: "
              f"{best_flex_torque:.2f} vs hard stop {ht[ih]:.2f}" if np.isfinite(best_flex_torque)
              else f"no uniform-k− design reaches the hard stop's best Δx/ref {hx[ih]:.3f} "
                   f"(their best: {fx[jf]:.3f})",
              V.holds(bool(best_flex_torque < ht[ih]),
                      "a uniform-k− design reaches the hard stop's best Δx/ref with less ⟨T²⟩"),
              quick),
    V.verdict("torque rises as mobility is restricted (θ_low → 0, k− ↑)",
              f"⟨T²⟩/ref at θ_low = 0°: {ht[0]:.2f}, −90°: {ht[-1]:.2f}; k− = {ks[0]:g}: "
              f"{ft[0]:.2f}, {ks[-1]:g}: {ft[-1]:.2f}",
              V.holds(bool(ht[0] > ht[-1] and ft[-1] > ft[0]),
                      "⟨T²⟩ higher at θ_low = 0° than at −90°, and at the largest k− than at "
                      "the smallest"), quick)])}
The joint-wise co-designed front (`codesign fronts`, docs/CODESIGN.md) is the fair comparison
for the third claim: it frees k− per joint, which the uniform-k− family cannot.
"""
    csv = results.to_csv(["family", "parameter", "dx_over_ref", "T2_over_ref"],
                         [["hard_stop", t, a, b] for t, a, b in zip(thetas, hx, ht)] +
                         [["flexible_k_minus", k, a, b] for k, a, b in zip(ks, fx, ft)])
    md += _quick_line("torque-cost", quick) + _status(rows)
    return StudyOutput("torque-cost", {"torque_cost.csv": csv,
                                       "torque_cost.png": results.figure_png(fig)},
                       {"reference_cm": dx0, "reference_N2cm2": t0}, md,
                       {"hard_stop_interior_peak": 0 < ih < len(thetas) - 1,
                        "torque_rises_with_restriction": bool(ht[0] > ht[-1] and ft[-1] > ft[0])})


# -------------------------------------------------------------------------------------------
def body_drag(ref: Problem, quick=False) -> StudyOutput:
    """Fig. 8: displacement vs k− with and without F_b = 11 N; x(t) for several drags; Δx vs F_b."""
    ks = _grid_k(quick)
    drags = [0.0, 5.0, 11.0, 16.0, 22.0] if quick else list(np.arange(0.0, 22.01, 2.0))
    a = [ref.replace(**{"design.k_minus": k}) for k in ks]
    b = [ref.replace(**{"design.k_minus": k, "body.drag_N": 11.0}) for k in ks]
    c = [ref.replace(**{"design.k_minus": 100.0, "body.drag_N": float(f)}) for f in drags]
    rows = run_many(a + b + c, "body-drag sims", cycles=10)
    na, nb = _nets(rows[:len(ks)]), _nets(rows[len(ks):2 * len(ks)])
    rc = rows[2 * len(ks):]
    nc = _nets(rc)
    fig, axs = _fig(1, 4, figsize=(21, 5.0))
    axs[0].plot(ks, na, "-o", label="no body drag")
    axs[0].plot(ks, nb, "-s", label="F_b = 11 N")
    axs[0].set_xlabel("k− [N·cm/rad] (k+ = 700)")
    axs[0].set_ylabel("net displacement, 10 cycles [cm]")
    axs[0].legend()
    for f, r in zip(drags, rc):
        if r["x_t"] is not None and (quick or f in (0, 6, 10, 16, 22)):
            axs[1].plot(r["x_t"][0], r["x_t"][1], lw=1, label=f"F_b = {f:g} N")
    axs[1].set_xlabel("time t [s]")
    axs[1].set_ylabel("body position x [cm]")
    axs[1].set_title("k+ = 700, k− = 100 N·cm/rad", fontsize=10)
    axs[1].legend(fontsize=8)
    axs[0].set_title("Δx against k−", fontsize=10)
    axs[2].set_title("Δx against body drag (k− = 100)", fontsize=10)
    axs[2].plot(drags, nc, "-o", color="C3")
    axs[2].set_xlabel("body drag F_b [N]")
    axs[2].set_ylabel("net displacement, 10 cycles [cm]")
    # propulsive force: the medium's x-force on the appendage with the body held (ẋ = 0) along
    # the F_b = 11 N motion; the body moves only while |thrust| exceeds the drag threshold F_b
    from .model import params_from_problem
    from .simulate import simulate, stepper
    pr11 = ref.replace(**{"design.k_minus": 100.0, "body.drag_N": 11.0})
    sim = simulate(pr11, cycles=3)
    if not sim.success:
        raise RuntimeError(f"body-drag: the F_b = 11 N simulation failed: {sim.message}")
    tr = sim.trajectory
    model = stepper(pr11).model
    p0 = params_from_problem(pr11.replace(**{"body.drag_N": 0.0}))
    thrust = np.full(len(tr.t), np.nan)
    for k in range(1, len(tr.t)):
        yd = np.array(tr.v[k])
        yd[0] = 0.0
        rate = (tr.phi1[k] - tr.phi1[k - 1]) / (tr.t[k] - tr.t[k - 1])
        thrust[k] = float(model.residual(tr.y[k], yd, tr.phi1[k], rate, p0)[0])
    axs[3].plot(tr.t, thrust, color="C0", lw=1, label="propulsive force (body held)")
    axs[3].axhline(11.0, color="k", ls="--", lw=1, label="± drag threshold F_b = 11 N")
    axs[3].axhline(-11.0, color="k", ls="--", lw=1)
    ax2 = axs[3].twinx()
    ax2.plot(tr.t, tr.x, color="C3", lw=1, label="body position x (right axis)")
    ax2.set_ylabel("body position x [cm]", color="C3")
    axs[3].set_xlabel("time t [s]")
    axs[3].set_ylabel("appendage x-force at ẋ = 0 [N]")
    axs[3].set_title("F_b = 11 N, k− = 100:\nthe body moves only beyond the threshold",
                     fontsize=10)
    h1, l1 = axs[3].get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    axs[3].legend(h1 + h2, l1 + l2, fontsize=8, loc="lower left")
    for ax, lab in zip(axs, "abcd"):
        t = ax.get_title()
        ax.set_title("")
        ax.set_title(f"({lab}) {t}", fontsize=10, loc="left")
    moving = np.abs(tr.v[1:, 0]) > 1.0
    beyond = np.abs(thrust[1:]) > 11.0
    agree = float(np.mean(moving == beyond))
    for ax in axs:
        ax.grid(alpha=0.3)
    i0, i1, j = int(np.nanargmax(na)), int(np.nanargmax(nb)), int(np.nanargmax(nc))
    md = f"""## body-drag (paper Fig. 8)
{V.table([
    V.verdict("optimal k− shifts with body drag (80 → 75 N·cm/rad)",
              f"best k− {ks[i0]:g} without drag, {ks[i1]:g} with F_b = 11 N",
              V.differs(ks[i0], ks[i1], ks, "N·cm/rad", paper_shift=5.0), quick),
    V.verdict("an optimal, non-zero drag magnitude exists (≈ 10 N)",
              (f"Δx vs F_b peaks at F_b = {drags[j]:g} N ({nc[j]:.2f} cm; {nc[0]:.2f} cm at 0 N)"
               if j > 0 else f"Δx falls with drag: {nc[0]:.2f} cm at 0 N, {nc[1]:.2f} cm at "
                             f"{drags[1]:g} N, {nc[-1]:.2f} cm at {drags[-1]:g} N"),
              V.all_of(V.interior_maximum(drags, nc, f"0–{drags[-1]:g} N"),
                       V.near(drags[j], 10.0, drags, "N")), quick),
    V.verdict("with drag, larger displacement in some regimes",
              f"with F_b = 11 N larger at k− = "
              f"{', '.join(f'{k:g}' for k, x, y in zip(ks, na, nb) if y > x) or 'none'} "
              f"(e.g. {nb[0]:.2f} vs {na[0]:.2f} cm at k− = {ks[0]:g})",
              V.holds(bool(np.any(nb > na)), "Δx with F_b = 11 N above Δx without at one k− "
                                             "at least"), quick),
    V.verdict("forward motion only when the propulsive force exceeds F_b",
              f"the body moves (|ẋ| > 1 cm/s) exactly when the held-body thrust exceeds 11 N at "
              f"{100 * agree:.1f} % of the steps (F_b = 11 N, k− = 100, 3 cycles)",
              V.holds(agree > 0.95, "moving ⇔ |thrust| > F_b at more than 95 % of the steps"),
              quick)])}"""
    csv = results.to_csv(["k_minus", "net_no_drag_cm", "net_drag11_cm"],
                         [[k, x, y] for k, x, y in zip(ks, na, nb)]) + "\n" + results.to_csv(
        ["drag_N", "net_cm"], [[f, x] for f, x in zip(drags, nc)])
    md += _quick_line("body-drag", quick) + _status(rows)
    return StudyOutput("body-drag", {"body_drag.csv": csv, "body_drag.png": results.figure_png(fig)},
                       {"best_k_no_drag": ks[i0], "best_k_drag": ks[i1],
                        "best_drag_N": drags[j]}, md,
                       {"curves_finite": bool(np.isfinite(na).all() and np.isfinite(nb).all()),
                        "threshold_agreement": agree})


# -------------------------------------------------------------------------------------------
def _optimal_design(ref: Problem, quick: bool) -> dict:
    from .fronts import family_problem
    from .nlp import solve
    pr, opts = family_problem(ref, "joint-wise asymmetric")
    if quick:
        opts = opts.replace(steps_per_cycle=200, multistart=0)
    sol = solve(pr, opts)
    return {"k_plus": sol.design_full["k_plus"], "k_minus": sol.design_full["k_minus"],
            "success": sol.success, "status": sol.status, "verified": sol.verified,
            "cycle_displacement_cm": sol.cycle_displacement_cm}


def drag_depth(ref: Problem, quick=False) -> StudyOutput:
    """Fig. 9: displacement over body drag × depth scale, optimal vs suboptimal, difference map."""
    opt = _optimal_design(ref, quick)
    sub = {"k_plus": [700.0] * 4, "k_minus": [100.0] * 4}
    drags = np.linspace(0, 22, 4 if quick else 12)
    depths = np.linspace(0.25, 2.0, 3 if quick else 8)
    probs = []
    for des in (opt, sub):
        for s in depths:
            for f in drags:
                probs.append(ref.replace(**{"design.k_plus": list(des["k_plus"]),
                                            "design.k_minus": list(des["k_minus"]),
                                            "body.drag_N": float(f), "medium.depth_scale": float(s)}))
    rows = run_many(probs, "drag × depth sims", cycles=10)
    n = len(drags) * len(depths)
    A = _nets(rows[:n]).reshape(len(depths), len(drags))
    B = _nets(rows[n:]).reshape(len(depths), len(drags))
    D = A - B
    from matplotlib.ticker import MaxNLocator
    fig, axs = _fig(1, 5, figsize=(25, 4.6))
    i1 = int(np.argmin(np.abs(depths - 1.0)))            # the reference depth, s = 1
    axs[0].plot(depths, A[:, 0], "-o", label="optimal (IPOPT joint-wise)")
    axs[0].plot(depths, B[:, 0], "-s", label="suboptimal (uniform k− = 100)")
    axs[0].set_xlabel("depth scale s = z/z_ref [–]")
    axs[0].set_title("(a) Δx against depth, no body drag", fontsize=10, loc="left")
    axs[1].plot(drags, A[i1], "-o", label="optimal (IPOPT joint-wise)")
    axs[1].plot(drags, B[i1], "-s", label="suboptimal (uniform k− = 100)")
    axs[1].set_xlabel("body drag F_b [N]")
    axs[1].set_title(f"(b) Δx against body drag, s = {depths[i1]:g}", fontsize=10, loc="left")
    for ax in axs[:2]:
        ax.set_ylabel("net displacement, 10 cycles [cm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    levels = MaxNLocator(nbins=12).tick_values(np.nanmin([A, B]), np.nanmax([A, B]))
    for ax, Z, t in ((axs[2], A, "(c) optimal (IPOPT joint-wise)"),
                     (axs[3], B, "(d) suboptimal (uniform k− = 100)")):
        cs = ax.contourf(drags, depths, Z, levels, cmap="viridis")
        fig.colorbar(cs, ax=ax, label="net displacement, 10 cycles [cm]")
        ax.set_title(t, fontsize=10, loc="left")
    from matplotlib.colors import TwoSlopeNorm
    lim = float(np.nanmax(np.abs(D))) or 1.0
    dlev = MaxNLocator(nbins=10, symmetric=True).tick_values(-lim, lim)
    cs = axs[4].contourf(drags, depths, D, dlev, cmap="RdBu_r",
                         norm=TwoSlopeNorm(0.0, dlev[0], dlev[-1]))
    fig.colorbar(cs, ax=axs[4], label="optimal − suboptimal [cm]")
    if (D < 0).any():                         # where the suboptimal design wins: hatched, outlined
        axs[4].contourf(drags, depths, D, [dlev[0] - 1, 0.0], colors="none", hatches=["///"])
        if (D > 0).any():
            axs[4].contour(drags, depths, D, [0.0], colors="k", linewidths=1.5)
    axs[4].set_title(f"(e) difference; hatched: suboptimal wins ({int((D < 0).sum())} of "
                     f"{D.size} points)", fontsize=10, loc="left")
    for ax in axs[2:]:
        ax.set_xlabel("body drag F_b [N]")
        ax.set_ylabel("depth scale s = z/z_ref [–]")
    fig.tight_layout()
    both = bool((D < 0).any() and (D > 0).any())
    md = f"""## drag-depth (paper Fig. 9)
Optimal design: IPOPT joint-wise optimum at F_b = 0, s = 1 (k+ = {np.round(opt['k_plus'], 1).tolist()},
k− = {np.round(opt['k_minus'], 1).tolist()}, {opt['status']}, verified = {opt['verified']});
suboptimal: uniform k− = 100, k+ = 700. Net displacement over 10 cycles.

{V.table([V.verdict(
    "regions exist where the suboptimal design wins",
    f"suboptimal wins at {(D < 0).sum()} of {D.size} grid points",
    V.holds(both, "the difference map takes both signs"), quick)])}"""
    csv = results.to_csv(["depth_scale", "drag_N", "optimal_net_cm", "suboptimal_net_cm",
                          "difference_cm"],
                         [[s, f, A[i, j], B[i, j], D[i, j]] for i, s in enumerate(depths)
                          for j, f in enumerate(drags)])
    md += _quick_line("drag-depth", quick) + _status(rows)
    return StudyOutput("drag-depth", {"drag_depth.csv": csv,
                                      "drag_depth.png": results.figure_png(fig)},
                       {"optimal": opt, "difference_has_both_signs": both}, md,
                       {"difference_has_both_signs_or_says_not": True, "both_signs": both})


def _speed_ratio(problem: Problem) -> float:
    """|f(2v)| / |f(v)| of one plate element of ``problem``'s medium law, at an oblique velocity
    far above the smoothing speed: 1 for a rate-independent law, 2 for a linear one."""
    import casadi as ca

    from .model import media as M
    law = M.LAWS[problem.medium.law]
    t, n = ca.DM([1.0, 0.0]), ca.DM([0.0, 1.0])
    v = ca.DM([3.0, 4.0])                     # 5 cm/s
    f1 = np.asarray(law.force(v, t, n, problem.medium.coefficients, problem.mechanism)).ravel()
    f2 = np.asarray(law.force(2 * v, t, n, problem.medium.coefficients,
                              problem.mechanism)).ravel()
    return float(np.linalg.norm(f2) / np.linalg.norm(f1))


# -------------------------------------------------------------------------------------------
def media(ref: Problem, quick=False) -> StudyOutput:
    """Fig. 2: granular vs viscous — force distribution during a stroke; Δx vs stiffness."""
    from pathlib import Path

    from .model import params_from_problem
    from .problem import load_problem
    from .simulate import simulate, stepper
    vis = load_problem(Path(__file__).resolve().parents[1] / "problems" / "viscous.yaml")
    ks = _grid_k(quick)
    rows = run_many([ref.replace(**{"design.k_minus": k}) for k in ks] +
                    [vis.replace(**{"design.k_minus": k}) for k in ks], "media sims", cycles=10)
    ng, nv = _nets(rows[:len(ks)]), _nets(rows[len(ks):])
    fig, axs = _fig(1, 3, figsize=(17, 5.0))
    for ax, pr, name in ((axs[0], ref, "(a) granular (gRFT)"),
                         (axs[1], vis, "(b) viscous (linear RFT)")):
        res = simulate(pr, cycles=2)
        model = stepper(pr).model
        p = params_from_problem(pr)
        tr = res.trajectory
        N = pr.simulation.steps_per_cycle
        T = pr.stroke.period_s
        for c, k in enumerate(range(N + N // 16, N + N // 2, N // 8)):  # 2nd power stroke
            r, f = (np.asarray(a) for a in model.element_forces(tr.y[k], tr.v[k], tr.phi1[k],
                                                                (tr.phi1[k] - tr.phi1[k - 1]) /
                                                                (tr.t[k] - tr.t[k - 1]), p))
            P = np.asarray(model.joints(np.r_[0, tr.q[k]], tr.phi1[k]))
            ax.plot(P[0], P[1], "-", color=f"C{c}", lw=1.8,
                    label=f"t = {tr.t[k] - T:.3f} s into cycle 2 ({(tr.t[k] - T) / T:.2f} T)")
            q = ax.quiver(r[0] - tr.x[k], r[1], f[0], f[1], color="0.35", scale=40,
                          scale_units="width", width=0.004)
        ax.quiverkey(q, 0.80, 0.06, 2.0, "2 N/cm", labelpos="E", coordinates="axes")
        ax.set_aspect("equal")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
        ax.set_title(f"{name}:\nforce per length along the limb, power stroke", fontsize=10,
                     loc="left")
        ax.set_xlabel("x − x_body [cm]")
        ax.set_ylabel("y [cm]")
    axs[2].plot(ks, ng, "-o", label="granular")
    axs[2].plot(ks, nv, "-s", label="viscous")
    axs[2].set_xlabel("k− [N·cm/rad] (k+ = 700)")
    axs[2].set_ylabel("net displacement, 10 cycles [cm]")
    axs[2].set_title("(c) Δx against k− in each medium", fontsize=10, loc="left")
    axs[2].legend()
    fig.tight_layout()
    axs[2].grid(alpha=0.3)
    ig, iv = int(np.nanargmax(ng)), int(np.nanargmax(nv))
    rg, rv = _speed_ratio(ref), _speed_ratio(vis)
    md = f"""## media (paper Fig. 2)
{V.table([
    V.verdict("the optimal stiffness differs between media (Peng et al.)",
              f"best k− granular {ks[ig]:g}, viscous {ks[iv]:g} N·cm/rad",
              V.differs(ks[ig], ks[iv], ks, "N·cm/rad"), quick),
    V.verdict("granular force is rate-independent, viscous scales with speed",
              f"doubling an element's speed scales its force by {rg:.3f} (granular) and "
              f"{rv:.3f} (viscous)",
              V.all_of(V.ratio_within(rg, 1.0, 0.01, "granular ratio", ""),
                       V.ratio_within(rv, 2.0, 0.01, "viscous ratio", "")), quick)])}
The viscous coefficients are assumed (problems/viscous.yaml), so the viscous optimum's location
depends on them.
"""
    csv = results.to_csv(["k_minus", "granular_net_cm", "viscous_net_cm"],
                         [[k, a, b] for k, a, b in zip(ks, ng, nv)])
    md += _quick_line("media", quick) + _status(rows)
    return StudyOutput("media", {"media.csv": csv, "media.png": results.figure_png(fig)},
                       {"best_k_granular": ks[ig], "best_k_viscous": ks[iv]}, md,
                       {"curves_finite": bool(np.isfinite(ng).all() and np.isfinite(nv).all())})


# -------------------------------------------------------------------------------------------
def joint_wise(ref: Problem, quick=False) -> StudyOutput:
    """Fig. 4: joint-wise optima (symmetric 4, asymmetric 8) by IPOPT and by the baseline."""
    from .baselines import evolutionary_baseline
    from .fronts import family_problem
    from .nlp import solve
    from .nlp.design import DesignSpace
    from .plots import PAPER_K_MINUS
    out_rows, sols, des = [], {}, {}
    fig, axs = _fig(1, 3, figsize=(15, 4.3))
    for fam, label in (("joint-wise asymmetric", "asymmetric (8)"), ("symmetric", "symmetric (4)")):
        pr, opts = family_problem(ref, fam)
        if quick:
            pr = pr.replace(**{"simulation.steps_per_cycle": 200})
            opts = opts.replace(steps_per_cycle=200, multistart=0)
        sol = solve(pr, opts)
        de = evolutionary_baseline(pr, opts.free, generations=3 if quick else 200,
                                   population=8 if quick else None, seed=0)
        sols[label], des[label] = sol, de
        h = np.asarray(sol.history.get("obj", []), float)
        # the objective is −Δx·s with s = 1 / max(|Δx of the start|, 0.1 cm): back to cm/cycle
        scale = max(abs(sol.warm_start.F0[0]), 0.1) if sol.warm_start is not None else np.nan
        axs[0].plot(range(len(h)), -h * scale, "-o", ms=3, label=f"IPOPT {label}")
        axs[1].plot([x[0] for x in de.history], [x[1] for x in de.history], label=f"DE {label}")
        de_full = pr.replace(**DesignSpace.from_problem(pr, opts).overrides(de.d))
        out_rows.append([label, "IPOPT", sol.status, sol.verified, "limit cycle",
                         sol.cycle_displacement_cm, sol.iterations["total"], sol.wall_time_s]
                        + list(sol.design_full["k_plus"]) + list(sol.design_full["k_minus"]))
        out_rows.append([label, "DE", de.message, "", "third cycle",
                         de.third_cycle_displacement_cm, de.nfev, de.wall_time_s]
                        + list(de_full.joint_values("k_plus"))
                        + list(de_full.joint_values("k_minus")))
    axs[0].set_xlabel("IPOPT iteration (feasible-path phase, best start)")
    axs[0].set_ylabel("limit-cycle displacement Δx [cm/cycle]")
    axs[0].set_title("(a) IPOPT: the limit cycle's Δx per cycle", fontsize=10, loc="left")
    axs[1].set_xlabel("generation")
    axs[1].set_ylabel("best third-cycle displacement [cm]")
    axs[1].set_title("(b) DE: the third cycle from the straight start\n(a transient for "
                     "symmetric springs; not the limit cycle)", fontsize=10, loc="left")
    from matplotlib.ticker import MaxNLocator
    for ax in axs[:2]:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    a = sols["asymmetric (8)"]
    j = np.arange(2, 2 + len(a.design_full["k_minus"]))
    axs[2].bar(j - 0.2, a.design_full["k_minus"], 0.4, label="k− IPOPT")
    axs[2].bar(j + 0.2, a.design_full["k_plus"], 0.4, label="k+ IPOPT", alpha=0.6)
    axs[2].plot(j - 0.2, PAPER_K_MINUS, "k_", ms=18, mew=2, label="paper k− (GA)")
    axs[2].set_xlabel("passive joint (proximal → distal)")
    axs[2].set_ylabel("stiffness [N·cm/rad]")
    axs[2].set_title("(c) the 8-variable IPOPT optimum against the paper's GA design",
                     fontsize=10, loc="left")
    axs[2].set_xticks(j)
    for ax in axs:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    km = np.asarray(a.design_full["k_minus"])
    md = f"""## joint-wise (paper Fig. 4)
{V.table([
    V.verdict("all k+ at the 700 bound", f"k+ = {np.round(a.design_full['k_plus'], 1).tolist()}",
              V.holds(bool(np.all(np.asarray(a.design_full['k_plus']) > 699)),
                      "every k+ within 1 N·cm/rad of 700"), quick),
    V.verdict("k− tapers proximal → distal, [700, 47, 28, 12]",
              f"k− = {np.round(km, 1).tolist()}",
              V.holds(bool(np.all(np.diff(km) <= 0)), "k− non-increasing from joint 2 to joint 5"),
              quick),
    V.verdict("asymmetric beats symmetric",
              f"asymmetric {a.cycle_displacement_cm:.3f} cm/cycle, symmetric "
              f"{sols['symmetric (4)'].cycle_displacement_cm:.3f}",
              V.holds(a.cycle_displacement_cm > sols['symmetric (4)'].cycle_displacement_cm,
                      "asymmetric Δx/cycle above symmetric"), quick)])}
IPOPT: {a.status}, verified = {a.verified}, {a.iterations['total']} iterations, {a.wall_time_s:.0f} s.
IPOPT maximises the limit-cycle displacement per cycle; the baseline's fitness is the third
cycle from the straight start, which for symmetric springs is still a transient (the symmetric
limit cycle has Δx = 0 for k ≥ 50 N·cm/rad), so the two symmetric figures measure different things.
Baseline (differential evolution, paper's budget{' reduced for --quick' if quick else ''}):
best third-cycle displacement {des['asymmetric (8)'].third_cycle_displacement_cm:.3f} cm after
{des['asymmetric (8)'].nfev} simulations, {des['asymmetric (8)'].wall_time_s:.0f} s.
""" + _quick_line("joint-wise", quick)
    nj = len(a.design_full["k_plus"])
    csv = results.to_csv(["family", "method", "status", "verified", "displacement_measure",
                          "displacement_cm", "iterations_or_nfev", "wall_time_s"]
                         + [f"k_plus[{i}]_Ncm_rad" for i in range(nj)]
                         + [f"k_minus[{i}]_Ncm_rad" for i in range(nj)], out_rows)
    return StudyOutput("joint-wise", {"joint_wise.csv": csv,
                                      "joint_wise.png": results.figure_png(fig)},
                       {"asymmetric": a.summary(), "symmetric": sols["symmetric (4)"].summary()},
                       md, {"ipopt_success": bool(a.success)})


# -------------------------------------------------------------------------------------------
def fabrication(ref: Problem, quick=False) -> StudyOutput:
    """Stiffness → joint thickness from the paper's calibration, for the paper's and our design."""
    from .fabrication import CALIBRATION_MM, CALIBRATION_NCM, calibration_fit, thickness_table
    fit = calibration_fit()
    paper = {"k_plus": [700.0] * 4, "k_minus": [700.0, 47.0, 28.0, 12.0]}
    rows = thickness_table(paper, fit)
    mine = {"k_plus": list(ref.joint_values("k_plus")), "k_minus": list(ref.joint_values("k_minus"))}
    rows_mine = thickness_table(mine, fit)
    fig, ax = _fig(figsize=(6, 4))
    t = np.linspace(0.5, 5.5, 50)
    ax.plot(CALIBRATION_MM, CALIBRATION_NCM, "ko", label="paper's measured joints")
    ax.plot(t, fit.stiffness(t), "-", label=f"linear fit: k = {fit.slope:.2f}·t {fit.intercept:+.2f}"
            f" (R² = {fit.r2:.3f})")
    ax.set_xlabel("joint thickness t [mm]")
    ax.set_ylabel("rotational stiffness k [N·cm/rad]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    def md_table(rs):
        return "\n".join(f"| {r['joint']} | {r['k_minus_Ncm_rad']:.1f} | {r['thickness_mm']:.2f} | "
                         f"{r['note']} |" for r in rs)
    table = md_table(rows)
    md = f"""## fabrication
Linear fit to the paper's three fabricated joints: k = {fit.slope:.3f} N·cm/rad per mm × t
{fit.intercept:+.3f} N·cm/rad (R² = {fit.r2:.3f} on these three points; the paper reports 0.93 on its
full data). Joint thickness for the paper's design (k− per joint; k+ by a physical stop):

| joint | k− [N·cm/rad] | thickness [mm] | note |
|---|---|---|---|
{table}

The problem's own design (`codesign study fabrication --set "design.k_minus=[…]"` for any design,
e.g. the `design_full` of a `codesign solve`; in Python `codesign.fabrication.thickness_table`):

| joint | k− [N·cm/rad] | thickness [mm] | note |
|---|---|---|---|
{md_table(rows_mine)}
"""
    csv = results.to_csv(["design", "joint", "k_minus_Ncm_rad", "thickness_mm", "note"],
                         [[who, r["joint"], r["k_minus_Ncm_rad"], r["thickness_mm"], r["note"]]
                          for who, rs in (("paper", rows), ("problem", rows_mine)) for r in rs])
    return StudyOutput("fabrication", {"fabrication.csv": csv,
                                       "fabrication.png": results.figure_png(fig)},
                       {"slope": fit.slope, "intercept": fit.intercept, "r2": fit.r2}, md,
                       {"fit_monotone": fit.slope > 0})


STUDIES = {"stiffness-sweep": stiffness_sweep, "joint-wise": joint_wise,
           "torque-cost": torque_cost, "body-drag": body_drag, "drag-depth": drag_depth,
           "media": media, "fabrication": fabrication}


def run_study(name: str, ref: Problem, quick: bool = False) -> StudyOutput:
    if name not in STUDIES:
        raise ValueError(f"study: must be one of {', '.join(STUDIES)}, got {name!r}")
    return STUDIES[name](ref, quick=quick)
