"""The fully actuated limb: its balance is the compliant model's with the springs replaced by
motors, its figures' gradients are exact, and an optimised motion holds its limits and budget."""
import numpy as np
import pytest

import codesign as cd
from codesign.actuated import ActuatedCycle
from codesign.model.assembly import build_actuated, build_model, params_from_problem
from codesign.validate import ProblemError


def test_the_balance_is_the_compliant_one_with_motors_for_springs(reference):
    """Along a simulated compliant cycle, the actuated balance's R_x is the compliant residual's
    body row (zero) and its motor torques are joint 1's torque and the spring-and-damper torques
    (the joints stay inside the fold limit, where the contact is zero)."""
    from codesign.model import springs
    pr = reference
    fn, model, p = build_actuated(pr), build_model(pr), params_from_problem(pr)
    tr = cd.simulate(pr.replace(**{"simulation.cycles": 2})).trajectory
    P = {b: p[model.layout.slice(b)] for b in model.layout.BLOCKS + ("drag_N", "depth_scale")}
    for k in (37, 150, 333, 401):
        h = tr.t[k] - tr.t[k - 1]
        rate = (tr.phi1[k] - tr.phi1[k - 1]) / h
        R, T = (np.asarray(a).ravel() for a in fn(tr.v[k, 0], tr.q[k], tr.v[k, 1:], tr.phi1[k],
                                                  rate, p))
        assert abs(R[0]) < 1e-8
        assert T[0] == pytest.approx(float(model.torque(tr.y[k], tr.v[k], tr.phi1[k], rate, p)),
                                     rel=1e-9)
        tau = np.asarray(springs.SPRINGS[pr.design.spring].torque(tr.q[k], P, pr.design)
                         + springs.damper_torque(tr.v[k, 1:], P["damping"])).ravel()
        assert np.allclose(T[1:], tau, rtol=1e-7, atol=1e-8)


def test_the_figures_gradients_match_central_differences(reference):
    cyc = ActuatedCycle(reference.replace(**{"mechanism.actuation": "all"}), 60, K=6)
    c = np.random.default_rng(3).uniform(-0.6, 0.6, (cyc.m, cyc.K))
    F, G = cyc.figures(c)
    eps = 1e-6
    for j in (0, 7, cyc.m * cyc.K - 1):
        up, dn = c.ravel().copy(), c.ravel().copy()
        up[j] += eps
        dn[j] -= eps
        fd = (cyc.figures(up)[0] - cyc.figures(dn)[0]) / (2 * eps)
        assert np.allclose(G[:, j], fd, rtol=1e-5, atol=1e-6)


def test_the_figures_hessians_match_central_differences_of_the_gradients(reference):
    """The exact Hessians IPOPT is given (the per-step reduced Hessians along the balance)
    against central differences of the exact gradients, every column, both figures."""
    cyc = ActuatedCycle(reference.replace(**{"mechanism.actuation": "all"}), 60, K=6)
    c = np.random.default_rng(3).uniform(-0.6, 0.6, (cyc.m, cyc.K))
    H = cyc.hessian(c)
    assert H.shape == (2, cyc.m * cyc.K, cyc.m * cyc.K)
    eps = 1e-6
    for j in range(cyc.m * cyc.K):
        up, dn = c.ravel().copy(), c.ravel().copy()
        up[j] += eps
        dn[j] -= eps
        fd = (cyc.figures(up)[1] - cyc.figures(dn)[1]) / (2 * eps)
        for i in range(2):
            assert np.allclose(H[i][:, j], fd[i], rtol=1e-5, atol=1e-5 * np.abs(fd[i]).max())
    assert np.allclose(H, H.transpose(0, 2, 1), rtol=1e-12, atol=1e-9)


def test_simulate_and_solve_refuse_a_fully_actuated_problem(reference):
    pr = reference.replace(**{"mechanism.actuation": "all"})
    with pytest.raises(ProblemError, match="mechanism.actuation: all drives every joint"):
        cd.simulate(pr)
    with pytest.raises(ProblemError, match="mechanism.actuation: all drives every joint"):
        cd.solve(pr, cd.SolveOptions(free=("design.k_minus",)))


@pytest.mark.slow
def test_an_optimised_motion_holds_its_budget_and_limits(reference):
    """A budget below the unconstrained optimum's ⟨ΣT²⟩: converged, verified (also at half the
    step), the budget held, every joint within its fold limit and rate bound at every grid
    point, and more displacement than the compliant reference design at a lower cost."""
    cyc = ActuatedCycle(reference.replace(**{"mechanism.actuation": "all"}), 200, K=8)
    free, c = cyc.solve(None)
    assert free.success and free.verified, free.message
    budget = 0.6 * free.torque_cost_N2cm2
    pt, c = cyc.solve(budget, c)
    assert pt.success and pt.verified, pt.message
    assert pt.torque_cost_N2cm2 <= budget * (1 + 1e-6)
    A, lb, ub = cyc.rows
    g = A @ c.ravel()
    assert np.all(g >= lb - 1e-6) and np.all(g <= ub + 1e-6)
    assert pt.cycle_displacement_cm < free.cycle_displacement_cm


@pytest.mark.slow
def test_a_front_point_that_a_cheaper_motion_beats_is_solved_again_from_it(reference):
    """undominate: a budget point below a verified motion of lower cost (a dent in the front)
    is solved from that motion's knots, and the answer is at least as good as that motion."""
    import dataclasses

    from codesign.actuated import undominate
    cyc = ActuatedCycle(reference.replace(**{"mechanism.actuation": "all"}), 200, K=6)
    free, _ = cyc.solve(None, resolves=0)
    low, _ = cyc.solve(0.5 * free.torque_cost_N2cm2, resolves=0)
    assert low.verified, low.message
    dent = dataclasses.replace(low, budget_N2cm2=0.7 * free.torque_cost_N2cm2,
                               cycle_displacement_cm=low.cycle_displacement_cm - 1.0)
    out = undominate(cyc, [free, dent, low])
    assert out[0] is free and out[2] is low                    # nothing beats these
    fixed = out[1]
    assert fixed is not dent and fixed.verified, fixed.message
    assert fixed.budget_N2cm2 == dent.budget_N2cm2
    assert fixed.torque_cost_N2cm2 <= dent.budget_N2cm2 * (1 + 1e-6)
    assert fixed.cycle_displacement_cm >= low.cycle_displacement_cm - 1e-9
