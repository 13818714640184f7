"""Planar serial-chain kinematics of the appendage.

Generalised coordinates g = (x, φ1, q_1..q_m), m = n − 1 passive joints:
- x [cm]: body position along +x (the body only translates; joint 1 sits at (x, 0));
- φ1 [rad]: absolute angle of link 1 from the body's +x axis (prescribed by the stroke);
- q_i [rad]: angle of link i+1 relative to link i, positive in the direction the power stroke's
  drag bends the distal links. The power stroke turns link 1 counter-clockwise (φ1: 0 → π), so
  distal links that trail the sweep turn clockwise relative to their parent:

      φ_1 = φ1,   φ_{j+1} = φ_j − q_j.

Link j runs from p_j to p_{j+1} = p_j + L (cos φ_j, sin φ_j), p_1 = (x, 0). A point at arc length
σ ∈ [0, L] on link j is r = p_j + σ t̂_j with t̂_j = (cos φ_j, sin φ_j), n̂_j = (−sin φ_j, cos φ_j).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

# 3-point Gauss–Legendre rule on [-1, 1]
GAUSS_NODES = np.array([-np.sqrt(3 / 5), 0.0, np.sqrt(3 / 5)])
GAUSS_WEIGHTS = np.array([5 / 9, 8 / 9, 5 / 9])


def link_angles(phi1, q):
    """Absolute link angles φ_j [rad] (list of n expressions) from φ1 and the passive angles q."""
    angles = [phi1]
    for i in range(q.shape[0]):
        angles.append(angles[-1] - q[i])
    return angles


def joint_positions(x, phi1, q, length):
    """Positions of joint 1 .. tip, a (2, n+1) expression [cm]."""
    pts = [ca.vertcat(x, 0)]
    for a in link_angles(phi1, q):
        pts.append(pts[-1] + length * ca.vertcat(ca.cos(a), ca.sin(a)))
    return ca.horzcat(*pts)


def quadrature_points(x, phi1, q, length):
    """Gauss points of every link: list of (r, t̂, n̂, weight·ds [cm]) with r (2,) [cm]."""
    out = []
    p = ca.vertcat(x, 0)
    for a in link_angles(phi1, q):
        t = ca.vertcat(ca.cos(a), ca.sin(a))
        n = ca.vertcat(-ca.sin(a), ca.cos(a))
        for xi, w in zip(GAUSS_NODES, GAUSS_WEIGHTS):
            sigma = 0.5 * length * (1 + xi)
            out.append((p + sigma * t, t, n, 0.5 * length * w))
        p = p + length * t
    return out
