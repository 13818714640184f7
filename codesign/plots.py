"""Figures. Every ``plot_*`` draws on the axes it is given (or new ones) and returns them; the
library never calls ``plt.show()``. Axis labels carry units.

One per result: :func:`plot_simulation` (body position over time), :func:`plot_solution` (the
co-designed cycle's body position), :func:`plot_front` (Δx against ⟨T²⟩); and the pieces they
and the multi-panel figures (:func:`simulation_figure`, :func:`solution_figure`) are made of.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _ax(ax):
    if ax is None:
        _, ax = plt.subplots()
    return ax


def plot_body_x(traj, ax=None):
    ax = _ax(ax)
    ax.plot(traj.t, traj.x, lw=1.2)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("body position x [cm]")
    ax.grid(alpha=0.3)
    return ax


def plot_joint_angles(traj, ax=None):
    ax = _ax(ax)
    for i in range(traj.q.shape[1]):
        ax.plot(traj.t, np.rad2deg(traj.q[:, i]), lw=1, label=f"joint {i + 2}")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("passive joint angle q [deg]")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return ax


def plot_torque(traj, ax=None):
    ax = _ax(ax)
    ax.plot(traj.t[1:], traj.torque[1:], lw=1, color="C3")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("actuator torque T [N·cm]")
    ax.grid(alpha=0.3)
    return ax


def plot_snapshots(traj, joints_fn, steps_per_cycle: int, n_snap: int = 12, ax=None):
    """Appendage shapes through the last simulated cycle, in the body frame (x − x_body)."""
    ax = _ax(ax)
    K = len(traj.t) - 1
    start = max(0, K - steps_per_cycle)
    idx = np.linspace(start, K, n_snap, endpoint=False).astype(int)
    cmap = plt.get_cmap("viridis")
    for j, k in enumerate(idx):
        P = np.asarray(joints_fn(np.r_[0.0, traj.q[k]], traj.phi1[k]))
        power = k - start < steps_per_cycle // 2
        ax.plot(P[0], P[1], marker="o", ms=2, lw=1.2, color=cmap(j / n_snap),
                ls="-" if power else "--")
    ax.plot([0], [0], "ks", ms=6)
    ax.set_aspect("equal")
    ax.set_xlabel("x − x_body [cm]")
    ax.set_ylabel("y [cm]")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, 1.0))
    ax.figure.colorbar(sm, ax=ax, label="time in the last cycle t/T [–]", shrink=0.8)
    ax.set_title("limb poses, last cycle: power stroke solid, recovery dashed", fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def _joints_fn(problem):
    from .simulate import stepper
    return stepper(problem).model.joints


def plot_simulation(result, ax=None):
    """Body position over time of a :class:`~codesign.simulate.SimulationResult`."""
    ax = plot_body_x(result.trajectory, ax)
    ax.set_title(f"net Δx = {result.net_displacement_cm:.3f} cm over {result.cycles} cycles",
                 fontsize=9)
    return ax


def plot_solution(sol, ax=None):
    """The co-designed periodic cycle's body position of a :class:`~codesign.nlp.CycleSolution`."""
    ax = plot_body_x(sol.trajectory, ax)
    ax.set_title(f"Δx/cycle = {sol.cycle_displacement_cm:.4f} cm, ⟨T²⟩ = "
                 f"{sol.torque_cost_N2cm2:.5g} N²·cm² ({sol.status})", fontsize=9)
    return ax


def plot_front(front, ax=None, label: str | None = None, color=None):
    """Δx per cycle against ⟨T²⟩ of a :class:`~codesign.pareto.ParetoFront`: non-dominated
    verified points joined, dominated ones hollow, failed or unverified ones as red crosses."""
    ax = _ax(ax)
    dx, t2, ok, nd = front.arrays()
    order = np.argsort(t2[nd])
    line, = ax.plot(t2[nd][order], dx[nd][order], "-o", color=color,
                    label=label or f"{front.name}: free {', '.join(front.free)}")
    dom = ok & ~nd
    if dom.any():
        ax.plot(t2[dom], dx[dom], "o", mfc="none", color=line.get_color())
    bad = ~ok & np.isfinite(dx) & np.isfinite(t2)
    if bad.any():
        ax.plot(t2[bad], dx[bad], "x", color="red", ms=8, mew=2)
    ax.set_xlabel("torque cost ⟨T²⟩ [N²·cm²]")
    ax.set_ylabel("displacement per cycle Δx [cm]")
    ax.grid(alpha=0.3)
    return ax


def simulation_figure(result, title: str = ""):
    fig, axs = plt.subplots(2, 2, figsize=(10, 7))
    traj = result.trajectory
    plot_body_x(traj, axs[0, 0])
    plot_joint_angles(traj, axs[0, 1])
    plot_torque(traj, axs[1, 0])
    plot_snapshots(traj, _joints_fn(result.problem), result.steps_per_cycle, ax=axs[1, 1])
    status = "converged" if result.success else f"FAILED: {result.status}"
    fig.suptitle(f"{title}  net Δx = {result.net_displacement_cm:.3f} cm over {result.cycles} "
                 f"cycles, ⟨T²⟩ = {result.torque_cost_N2cm2:.4g} N²·cm²  [{status}]", fontsize=9)
    fig.tight_layout()
    return fig


def plot_sweep(values, net, success, param: str, ax=None, label=None, unit: str = ""):
    ax = _ax(ax)
    values, net, success = map(np.asarray, (values, net, success))
    ax.plot(values, net, "-o", ms=4, label=label)
    if (~success).any():
        ax.plot(values[~success], np.zeros((~success).sum()), "rx", ms=8,
                label="simulation failed")
    ax.set_xlabel(f"{param} {unit}".strip())
    ax.set_ylabel("net displacement over the run [cm]")
    ax.grid(alpha=0.3)
    if label or (~success).any():
        ax.legend()
    return ax


PAPER_K_MINUS = (700.0, 47.0, 28.0, 12.0)   # the paper's GA optimum (k+ = 700 on every joint)


def plot_design(design_full: dict, ax=None, paper: bool = True):
    """Stiffness per passive joint (proximal → distal), with the paper's GA design for scale."""
    ax = _ax(ax)
    kp, km = np.asarray(design_full["k_plus"]), np.asarray(design_full["k_minus"])
    j = np.arange(len(kp)) + 2
    ax.bar(j - 0.2, kp, 0.4, label="k+ (this design)", color="C0")
    ax.bar(j + 0.2, km, 0.4, label="k− (this design)", color="C1")
    if paper and len(kp) == len(PAPER_K_MINUS):
        ax.plot(j + 0.2, PAPER_K_MINUS, "k_", ms=18, mew=2, label="paper GA k− (k+ = 700)")
    ax.set_xticks(j)
    ax.set_xlabel("passive joint (proximal → distal)")
    ax.set_ylabel("stiffness [N·cm/rad]")
    top = max(float(np.max(kp)), float(np.max(km)), max(PAPER_K_MINUS) if paper else 0.0)
    ax.set_ylim(0, 1.3 * top if top > 0 else 1.0)           # room for the legend above the bars
    ax.legend(fontsize=7, loc="upper center", ncol=3)
    ax.grid(alpha=0.3, axis="y")
    return ax


def plot_stroke(traj, problem, ax=None):
    """The stroke of a cycle, φ1 and its rate over the period, against the paper's triangle
    (0 → 180° → 0 at constant speed) for reference; the range and rate limits dashed."""
    ax = _ax(ax)
    T = problem.stroke.period_s
    t = np.asarray(traj.t) - traj.t[0]
    phi = np.rad2deg(np.asarray(traj.phi1))
    tri = 180.0 * (1 - np.abs(1 - 2 * np.mod(t / T, 1.0)))
    ax.plot(t, phi, color="C0", lw=1.6, label="stroke φ1")
    ax.plot(t, tri, color="0.5", lw=1, ls="--", label="paper's triangle")
    for b in problem.stroke.range_deg:
        ax.axhline(b, color="C0", lw=0.6, ls=":")
    ax.set_xlabel("time in the cycle t [s]")
    ax.set_ylabel("link-1 angle φ1 [deg]")
    ax2 = ax.twinx()
    rate = np.diff(phi) / np.diff(t)
    ax2.step(t[1:], rate, where="pre", color="C3", lw=1, label="rate dφ1/dt (right)")
    lim = problem.stroke.rate_limit_deg_s
    ax2.axhline(lim, color="C3", lw=0.6, ls=":")
    ax2.axhline(-lim, color="C3", lw=0.6, ls=":", label="limits (dotted)")
    ax2.set_ylabel("rate [deg/s]", color="C3")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower center")
    ax.grid(alpha=0.3)
    return ax


def solution_figure(sol, title: str = ""):
    fig, axs = plt.subplots(2, 3, figsize=(16, 7.5))
    traj = sol.trajectory
    plot_body_x(traj, axs[0, 0])
    plot_joint_angles(traj, axs[0, 1])
    plot_torque(traj, axs[0, 2])
    plot_snapshots(traj, _joints_fn(sol.problem), sol.steps_per_cycle, ax=axs[1, 0])
    if "k_plus" in sol.design_full and sol.design_full["k_plus"]:
        plot_design(sol.design_full, axs[1, 1])
    plot_stroke(traj, sol.problem, axs[1, 2])
    lines = [f"objective: {sol.objective}; IPOPT: {sol.status}; "
             f"{sol.iterations['total']} iterations; verified: {sol.verified}"]
    axs[1, 1].set_title(lines[0], fontsize=8)
    state = ("optimal, verified" if sol.success else
             f"NOT A VERIFIED OPTIMUM: {sol.status}, verified={sol.verified}")
    fig.suptitle(f"{title}  Δx/cycle = {sol.cycle_displacement_cm:.4f} cm, ⟨T²⟩ = "
                 f"{sol.torque_cost_N2cm2:.5g} N²·cm²  [{state}]", fontsize=9)
    fig.tight_layout()
    return fig


def animation_gif(traj, problem, steps_per_cycle: int, *, cycles: int = 1, frames: int = 60,
                  fps: int = 20, title: str = "") -> bytes:
    """A GIF of the limb over the last ``cycles`` cycles of ``traj`` in the world frame (the
    body moves), through matplotlib's Pillow writer; ``frames`` frames per cycle. Returns the
    file's bytes."""
    import tempfile
    from pathlib import Path

    from matplotlib.animation import FuncAnimation, PillowWriter
    joints = _joints_fn(problem)
    K = len(traj.t) - 1
    start = max(0, K - cycles * steps_per_cycle)
    idx = np.linspace(start, K, frames * cycles, endpoint=False).astype(int)
    P = [np.asarray(joints(np.r_[0.0, traj.q[k]], traj.phi1[k])) for k in idx]
    xs = [traj.x[k] for k in idx]
    allx = np.concatenate([p[0] + x for p, x in zip(P, xs)])
    ally = np.concatenate([p[1] for p in P])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.set_xlim(allx.min() - 1, allx.max() + 1)
    ax.set_ylim(min(ally.min(), 0) - 1, ally.max() + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm] (world frame)")
    ax.set_ylabel("y [cm]")
    ax.grid(alpha=0.3)
    line, = ax.plot([], [], "-o", color="C0", ms=3, lw=2)
    body, = ax.plot([], [], "ks", ms=8)
    trail, = ax.plot([], [], "-", color="0.6", lw=1)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", fontsize=8)
    ax.set_title(title, fontsize=9)
    T = problem.stroke.period_s

    def draw(j):
        p, x = P[j], xs[j]
        line.set_data(p[0] + x, p[1])
        body.set_data([x], [0.0])
        trail.set_data(xs[:j + 1], np.zeros(j + 1))
        t = traj.t[idx[j]]
        label.set_text(f"t = {t:.3f} s ({(t % T) / T:.2f} T), x_body = {x:.2f} cm")
        return line, body, trail, label
    anim = FuncAnimation(fig, draw, frames=len(idx), blit=True)
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "limb.gif"
        anim.save(f, writer=PillowWriter(fps=fps))
        data = f.read_bytes()
    plt.close(fig)
    return data
