"""Closed-form checks of each piece of the symbolic model."""
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from codesign.model import build_model, params_from_problem
from codesign.model import media, springs

G = dict(C_S=0.12, C_F=0.05, gamma0=0.2, z_mid_cm=14.0)
MECH = SimpleNamespace(plate_height_cm=2.0)


def granular(v, angle=0.0, eps=1.0):
    t = np.array([np.cos(angle), np.sin(angle)])
    n = np.array([-np.sin(angle), np.cos(angle)])
    f = media.granular_force(ca.DM(v), ca.DM(t), ca.DM(n), media.Granular(eps_cm_s=eps, **G),
                             MECH)
    f = np.asarray(ca.evalf(f)).ravel()
    return f, f @ t, f @ n


def test_force_is_zero_at_zero_velocity():
    f, _, _ = granular([0.0, 0.0], angle=0.7)
    assert np.all(f == 0.0)


@pytest.mark.parametrize("seed", range(5))
def test_force_opposes_motion(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        v = rng.normal(size=2) * 10 ** rng.uniform(-2, 2)
        f, _, _ = granular(v, angle=rng.uniform(0, 2 * np.pi))
        assert f @ v < 0


def test_perpendicular_force_at_90_degrees_and_zero_at_0():
    """ψ = 90°: |F_perp| = C_S cos γ0 + C_F per unit depth and plate area (ε ≪ |v|)."""
    _, fpar, fperp = granular([0.0, 1e6], angle=0.0)
    zh = G["z_mid_cm"] * MECH.plate_height_cm
    assert -fperp / zh == pytest.approx(G["C_S"] * np.cos(G["gamma0"]) + G["C_F"], rel=1e-10)
    assert fpar == 0.0
    _, fpar, fperp = granular([1e6, 0.0], angle=0.0)     # ψ = 0: motion along the plate
    assert fperp == 0.0
    assert -fpar / zh == pytest.approx(G["C_F"], rel=1e-10)


def test_granular_matches_maladen_closed_form():
    """F_perp = C_S sin β0 + C_F sin ψ with tan β0 = cot γ0 sin ψ; F_par = C_F cos ψ (ε → 0)."""
    zh = G["z_mid_cm"] * MECH.plate_height_cm
    for psi in np.linspace(0.05, np.pi / 2 - 0.05, 7):
        _, fpar, fperp = granular([1e6 * np.cos(psi), 1e6 * np.sin(psi)], eps=1e-9)
        beta0 = np.arctan(np.sin(psi) / np.tan(G["gamma0"]))
        assert -fperp / zh == pytest.approx(G["C_S"] * np.sin(beta0) + G["C_F"] * np.sin(psi),
                                            rel=1e-9)
        assert -fpar / zh == pytest.approx(G["C_F"] * np.cos(psi), rel=1e-9)


def test_rate_independent_up_to_smoothing():
    f1, _, _ = granular([3.0, 4.0], eps=1e-8)
    f2, _, _ = granular([300.0, 400.0], eps=1e-8)
    np.testing.assert_allclose(f1, f2, rtol=1e-12)


def _tau(fun, q, *a):
    return np.asarray(ca.evalf(fun(ca.DM(q), *a))).ravel()


@pytest.mark.parametrize("kp,km", [(700, 100), (100, 700), (50, 50), (0, 300)])
def test_smoothed_spring_approaches_piecewise_linear(kp, km):
    q = np.linspace(-1, 1, 2001)
    exact = -np.where(q > 0, kp * q, km * q)
    errs = []
    for delta in (1e-1, 1e-2, 1e-3, 1e-4):
        err = np.max(np.abs(_tau(springs.asymmetric_torque, q, kp, km, delta) - exact))
        assert err <= abs(kp - km) * delta / 2 * (1 + 1e-9)   # sp(0) − 0 = 0; max gap δ/2 at q=0
        errs.append(err)
    if kp != km:
        assert errs == sorted(errs, reverse=True) and errs[-1] < 1e-4 * abs(kp - km)


def test_hard_stop_is_free_inside_and_stiff_outside():
    th, K, d = np.deg2rad(-45), 5000.0, 1e-4
    inside = np.linspace(th + 0.01, -0.01, 50)
    assert np.max(np.abs(_tau(springs.hard_stop_torque, inside, th, K, d))) < K * d
    assert _tau(springs.hard_stop_torque, [0.1], th, K, d)[0] == pytest.approx(-K * 0.1, rel=1e-3)
    assert _tau(springs.hard_stop_torque, [th - 0.1], th, K, d)[0] == pytest.approx(K * 0.1, rel=1e-3)


def test_kinematics_known_angles(reference):
    m = build_model(reference)
    P = np.asarray(m.joints([3.0, 0, 0, 0, 0], np.pi / 2))
    np.testing.assert_allclose(P[0], 3.0, atol=1e-14)
    np.testing.assert_allclose(P[1], [0, 2, 4, 6, 8, 10], atol=1e-14)
    # power-stroke bending q > 0 turns distal links clockwise (trailing a counter-clockwise sweep)
    P = np.asarray(m.joints([0, np.pi / 2, 0, 0, 0], 0.0))
    np.testing.assert_allclose(P[:, :3], [[0, 2, 2], [0, 0, -2]], atol=1e-14)


def _args(seed, m):
    rng = np.random.default_rng(seed)
    return (np.r_[rng.normal(), rng.normal(size=m) * 0.5], rng.normal(size=1 + m) * 5,
            rng.uniform(0, np.pi), rng.choice([-5.4, 5.4]))


@pytest.mark.parametrize("seed", range(3))
def test_virtual_work_matches_direct_sums(reference, seed):
    """R_x is the sum of element x-forces; T is minus their moment about joint 1."""
    m = build_model(reference)
    p = params_from_problem(reference.replace(**{"design.k_plus": 0, "design.k_minus": 0,
                                                 "design.damping": 0}))
    y, yd, phi, phid = _args(seed, 4)
    r, f = (np.asarray(a) for a in m.element_forces(y, yd, phi, phid, p))
    w = np.tile([5 / 9, 8 / 9, 5 / 9], 5) * 1.0    # Gauss weights × L/2 (L = 2 cm)
    R = np.asarray(m.residual(y, yd, phi, phid, p)).ravel()
    assert R[0] == pytest.approx(np.sum(w * f[0]), rel=1e-12)
    rel = r - np.array([[y[0]], [0.0]])
    moment = np.sum(w * (rel[0] * f[1] - rel[1] * f[0]))
    assert float(m.torque(y, yd, phi, phid, p)) == pytest.approx(-moment, rel=1e-12)


def test_depth_scale_multiplies_medium_forces(reference):
    m = build_model(reference)
    free = {"design.k_plus": 0, "design.k_minus": 0, "design.damping": 0}
    y, yd, phi, phid = _args(7, 4)
    R1 = np.asarray(m.residual(y, yd, phi, phid, params_from_problem(reference.replace(**free))))
    R2 = np.asarray(m.residual(y, yd, phi, phid, params_from_problem(
        reference.replace(**free, **{"medium.depth_scale": 0.25}))))
    np.testing.assert_allclose(R2, 0.25 * R1, rtol=1e-12)


def test_viscous_law_is_linear_in_velocity():
    from codesign.problem import load_problem
    from .conftest import PROBLEMS
    vis = load_problem(PROBLEMS / "viscous.yaml", ["design.k_plus=0", "design.k_minus=0"])
    m = build_model(vis)
    p = params_from_problem(vis)
    y, yd, phi, phid = _args(3, 4)
    R1 = np.asarray(m.residual(y, yd, phi, phid, p))
    R2 = np.asarray(m.residual(y, 3 * yd, phi, 3 * phid, p))
    np.testing.assert_allclose(R2, 3 * R1, rtol=1e-12)


def test_body_drag_is_smoothed_coulomb(reference):
    m = build_model(reference)
    p0 = params_from_problem(reference)
    p11 = params_from_problem(reference.replace(**{"body.drag_N": 11}))
    y, yd, phi, phid = _args(1, 4)
    for xd in (-50.0, 0.0, 0.3, 50.0):
        yd[0] = xd
        d = float(m.residual(y, yd, phi, phid, p11)[0] - m.residual(y, yd, phi, phid, p0)[0])
        assert d == pytest.approx(-11 * xd / np.sqrt(xd ** 2 + 1.0), abs=1e-12)


def test_any_number_of_links(reference):
    for n in (2, 3, 8):
        p = reference.replace(**{"mechanism.links": n})
        m = build_model(p)
        assert m.residual.size1_out(0) == n
