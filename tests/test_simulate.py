"""Forward simulator: physics checks, convergence in the step, robustness over the paper's ranges."""
import itertools
import math

import numpy as np
import pytest

from codesign.model import params_from_problem
from codesign.simulate import simulate, stepper


def test_symmetric_springs_give_zero_steady_displacement(reference):
    """Mirror symmetry: with τ odd in q, the recovery stroke is the mirror image (x → −x) of the
    power stroke, so on a mirror-symmetric limit cycle their displacements cancel.

    Not tested here, because it is not true: for soft springs (k ≲ 20 N·cm/rad) the attractor
    reached from the straight start is a symmetry-broken cycle (about −1 cm/cycle at k = 10..20);
    see docs/MODEL_NOTES.md."""
    asym = simulate(reference.replace(**{"design.k_plus": 700, "design.k_minus": 100}))
    scale = abs(asym.cycle_displacement_cm[-1])
    for k in (100, 350, 700):
        res = simulate(reference.replace(**{"design.k_plus": k, "design.k_minus": k}))
        assert res.success
        assert abs(res.cycle_displacement_cm[-1]) < 1e-9 * scale


def test_asymmetric_gives_clearly_positive_displacement(reference):
    res = simulate(reference.replace(**{"design.k_plus": 700, "design.k_minus": 100}))
    assert res.success and res.unrecovered_steps == 0
    assert res.cycle_displacement_cm[-1] > 1.0          # cm per cycle, vs < 1e-9 symmetric
    assert res.net_displacement_cm > 10 * 1.0
    # the cycle repeats: steady state reached well within 10 cycles
    assert abs(res.cycle_displacement_cm[-1] - res.cycle_displacement_cm[-2]) < 1e-9


def test_halving_the_step_changes_displacement_by_under_one_percent(reference):
    res = simulate(reference.replace(**{"design.k_minus": 100}), halving=True)
    assert res.halving["success"]
    assert res.halving["rel_change_net_displacement"] < 0.01
    assert res.halving["rel_change_torque_cost"] < 0.01


def test_figures_of_merit_are_consistent(reference):
    res = simulate(reference)
    tr = res.trajectory
    assert res.net_displacement_cm == pytest.approx(sum(res.cycle_displacement_cm), rel=1e-12)
    assert res.third_cycle_displacement_cm == res.cycle_displacement_cm[2]
    assert res.torque_cost_N2cm2 == pytest.approx(np.mean(tr.torque[1:] ** 2), rel=1e-12)
    assert res.max_residual <= reference.simulation.newton_tol
    # every accepted step satisfies the implicit-Euler equations (re-evaluated here)
    m = stepper(reference).model
    p = params_from_problem(reference)
    h = tr.t[1] - tr.t[0]
    for k in range(0, len(tr.t) - 1, 97):
        v = (tr.y[k + 1] - tr.y[k]) / h
        G = np.asarray(m.step_residual(v, tr.y[k], tr.phi1[k], tr.phi1[k + 1], h, p))
        assert np.max(np.abs(G)) <= 1.01 * reference.simulation.newton_tol


def test_unrecoverable_step_is_reported_not_accepted(reference):
    bad = reference.replace(**{"simulation.newton_tol": 1e-18, "simulation.max_subdivisions": 0})
    res = simulate(bad, cycles=1)
    assert not res.success and res.status == "step_failed"
    assert res.failed_step == 1 and "step 1 " in res.message
    assert math.isnan(res.net_displacement_cm) and math.isnan(res.torque_cost_N2cm2)


def test_compiled_block_equals_interpreted(reference):
    st = stepper(reference)
    p = params_from_problem(reference)
    phi = np.linspace(0, 1.0, st.block + 1)
    args = (np.r_[np.zeros(5), np.zeros(5), 5.4], np.vstack([phi[:-1], phi[1:]]),
            reference.stroke.period_s / 400, p)
    a = [np.asarray(x) for x in st.block_function(*args)]
    b = [np.asarray(x) for x in st._fast(*args)]
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-10, atol=1e-12)


RANGE_GRID = list(itertools.product([0, 10, 350, 700], [0, 47, 700], [0, 22], [0.25, 2]))


@pytest.mark.parametrize("kp,km,fb,s", RANGE_GRID)
def test_paper_ranges_complete_without_unrecovered_steps(reference, kp, km, fb, s):
    res = simulate(reference.replace(**{"design.k_plus": kp, "design.k_minus": km,
                                        "body.drag_N": fb, "medium.depth_scale": s}), cycles=3)
    assert res.success, res.message
    assert res.unrecovered_steps == 0 and res.max_residual <= reference.simulation.newton_tol


@pytest.mark.parametrize("theta", [-90, -45, -30, 0])
@pytest.mark.parametrize("fb", [0, 11, 22])
def test_hard_stop_range_completes(reference, theta, fb):
    hs = reference.replace(**{"design.spring": "hard_stop", "design.theta_low_deg": theta,
                              "body.drag_N": fb})
    res = simulate(hs, cycles=3)
    assert res.success, res.message


@pytest.mark.slow
def test_paper_ranges_random_designs(reference):
    """200 random designs over the paper's full ranges, 10 cycles each."""
    rng = np.random.default_rng(2026)
    for _ in range(200):
        spring = rng.choice(["asymmetric", "hard_stop"])
        pr = reference.replace(**{
            "design.spring": str(spring),
            "design.k_plus": rng.uniform(0, 700, 4).round(3).tolist(),
            "design.k_minus": rng.uniform(0, 700, 4).round(3).tolist(),
            "design.theta_low_deg": float(rng.uniform(-90, 0)),
            "body.drag_N": float(rng.uniform(0, 22)),
            "medium.depth_scale": float(rng.uniform(0.25, 2))})
        res = simulate(pr)
        assert res.success, (pr.design, pr.body, pr.medium.depth_scale, res.message)
