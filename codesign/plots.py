"""Figures. Every ``plot_*`` draws on the axes it is given (or new ones) and returns them; the
library never calls ``plt.show()``. Axis labels carry units."""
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
    ax.set_title("last cycle: power (solid), recovery (dashed)", fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def simulation_figure(result, model, title: str = ""):
    fig, axs = plt.subplots(2, 2, figsize=(10, 7))
    traj = result.trajectory
    plot_body_x(traj, axs[0, 0])
    plot_joint_angles(traj, axs[0, 1])
    plot_torque(traj, axs[1, 0])
    plot_snapshots(traj, model.joints, result.steps_per_cycle, ax=axs[1, 1])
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
