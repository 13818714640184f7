"""One admissible set for every method (the fold contact), and a solve that never returns a
design worse than one it has evaluated."""
import numpy as np
import pytest

import codesign as cd
from codesign.model import springs
from codesign.nlp import solver as solve_module

from .conftest import PROBLEMS

SOFT = ["design.k_minus=10", "design.k_plus=50"]      # folds the proximal joints ~90°


def _max_fold_deg(traj):
    return float(np.rad2deg(np.abs(traj.q).max()))


def test_fold_contact_is_exactly_zero_inside_the_limit_and_stiff_beyond():
    import casadi as ca
    q = ca.SX.sym("q")
    f = ca.Function("f", [q], [springs.fold_torque(q, np.pi / 2, 5000.0, 0.01)])
    inside = np.linspace(-np.pi / 2, np.pi / 2, 101)
    assert np.all(np.asarray(f(ca.DM(inside).T)).ravel() == 0.0)       # not merely small
    assert float(f(np.pi / 2 + 0.1)) == pytest.approx(-5000.0 * (0.1 - 0.005))
    assert float(f(-np.pi / 2 - 0.1)) == pytest.approx(5000.0 * (0.1 - 0.005))
    # C¹ at the onset: the torque's slope rises continuously from 0
    assert float(f(np.pi / 2 + 0.005)) == pytest.approx(-5000.0 * 0.005 ** 2 / 0.02)


def test_reference_figures_are_unchanged_by_the_fold_contact(reference):
    """The reference stays inside 180° (max 68°), where the contact is exactly zero."""
    res = cd.simulate(reference)
    assert _max_fold_deg(res.trajectory) < 90.0
    assert res.net_displacement_cm == pytest.approx(41.20502135096392, rel=1e-12)
    assert res.torque_cost_N2cm2 == pytest.approx(12131.588061988834, rel=1e-12)


@pytest.mark.parametrize("limit", [60.0, 75.0])
def test_a_joint_pushed_against_the_fold_limit_stays_there(reference, limit):
    soft = cd.load_problem(PROBLEMS / "reference.yaml", SOFT)
    assert _max_fold_deg(cd.simulate(soft, cycles=3).trajectory) > limit + 10   # would fold
    stopped = soft.replace(**{"mechanism.fold_limit_deg": limit})
    sim = cd.simulate(stopped, cycles=3)
    assert sim.success and _max_fold_deg(sim.trajectory) <= limit + 2.0
    # 400 steps per cycle: at 200 this design's Δx changes by 2.5 % at half the step, beyond
    # the 2 % that `verified` allows (1.3 % at 400)
    sol = cd.solve(stopped, cd.SolveOptions(multistart=0, free=("design.k_minus",),
                                            steps_per_cycle=400,
                                            bounds={"design.k_minus": [0, 50]}))
    assert sol.success, sol.message
    assert _max_fold_deg(sol.trajectory) <= limit + 2.0           # the NLP's cycle too


def test_a_solve_never_returns_worse_than_its_start():
    """From a design worth 5.43 cm/cycle (an NSGA-II result; every joint within 178.4°), the
    solve must not come back lower (it once returned 5.107 after IPOPT moved the start)."""
    start = cd.load_problem(PROBLEMS / "reference.yaml", [
        "design.k_plus=[659.0, 573.0, 239.7, 19.27]", "design.k_minus=[62.59, 26.31, 23.13, 2.48]"])
    sol = cd.solve(start, cd.SolveOptions(multistart=0, free=("design.k_plus", "design.k_minus")))
    assert sol.success, sol.message
    first = sol.starts[0]
    assert first["start_cycle_displacement_cm"] == pytest.approx(5.4303, abs=1e-3)
    assert sol.cycle_displacement_cm >= first["start_cycle_displacement_cm"]


def test_worse_than_seen_is_reported_not_returned_as_success(reference):
    """The check on synthetic figures: just inside and just outside its tolerance."""
    from codesign.nlp import CycleEquations, DesignSpace
    opts = cd.SolveOptions(multistart=0, free=("design.k_minus",), steps_per_cycle=200)
    eq = CycleEquations(reference, DesignSpace.from_problem(reference, opts), 200)
    ctx = solve_module._Context(reference, opts, eq, np.array([4.0, 1e4]))
    seen = {"w": np.zeros(1), "F": np.array([4.0, 1e4]), "d": np.array([0.1]), "label": "start"}
    tol = solve_module.SEEN_RTOL * 4.0 / 4.0                 # scaled objective is −Δx/4 = −1
    inside = {"w": np.zeros(1), "dx": 4.0 * (1 - 0.5 * tol), "T2": 1e4}
    outside = {"w": np.zeros(1), "dx": 4.0 * (1 - 2.0 * tol), "T2": 1e4}
    assert solve_module._seen_check(ctx, inside, seen) is None
    status, message = solve_module._seen_check(ctx, outside, seen)
    assert status == "worse_than_seen" and "start" in message and "k_minus" in message


def test_global_search_is_the_default(reference):
    """SolveOptions() runs DEFAULT_MULTISTART further seeded starts (on local processes) and
    reports the distinct optima with how many starts reached each."""
    from codesign.nlp.options import DEFAULT_MULTISTART
    opts = cd.SolveOptions(free=("design.k_minus",), steps_per_cycle=200)
    assert opts.multistart == DEFAULT_MULTISTART > 0
    sol = cd.solve(reference, opts)
    assert sol.success and len(sol.starts) == 1 + DEFAULT_MULTISTART
    assert sol.screening == ()          # the default screening grid (200) is not coarser here
    assert sum(o["starts"] for o in sol.optima) == len(sol.starts)
    best = max(s["cycle_displacement_cm"] for s in sol.starts)
    assert sol.cycle_displacement_cm >= best - 1e-9
    assert sum(s["won"] for s in sol.starts) == 1


def test_a_screened_multistart_refines_its_best_distinct_optima(tmp_path):
    """With a screening grid coarser than the solve's, the further starts are searched there and
    the screen_keep best distinct optima they reach are solved from on the solve's own grid;
    the answer is at least every start on that grid, and the record round-trips."""
    four = cd.load_problem(PROBLEMS / "reference.yaml", ["design.k_minus=[100,100,100,100]"])
    opts = cd.SolveOptions(free=("design.k_minus",), steps_per_cycle=200, multistart=5,
                           screen_steps_per_cycle=100, screen_keep=2)
    sol = cd.solve(four, opts, executor=cd.SerialExecutor())     # 4 k−: several optima
    assert sol.success, sol.message
    scr = sol.screening
    assert len(scr) == 5 and all(s["steps_per_cycle"] == 100 for s in scr)
    refined = [s for s in scr if s["refined"]]
    assert len(refined) == 2 and len({s["cycle_displacement_cm"] for s in scr}) > 2
    # the starts on 200 steps: the problem's own design, then one per refined screen optimum,
    # started at that optimum's design
    assert [s["from"] for s in sol.starts][0] == "start" and len(sol.starts) == 1 + len(refined)
    for r in refined:                     # (the starts come in the screen's rank order)
        s = [s for s in sol.starts if s["from"] == r["from"] + " (from its 100-step optimum)"]
        assert len(s) == 1 and s[0]["start"] == pytest.approx(r["design"], rel=1e-12)
    # a screen optimum left out is no better than the worst refined one, or the same design
    worst = min(r["cycle_displacement_cm"] for r in refined)
    for s in scr:
        if not s["refined"]:
            same = any(max(abs(s["design"][k] - r["design"][k]) for k in s["design"]) < 0.7
                       for r in refined)                       # 1e-3 of the [0, 700] range
            assert same or s["cycle_displacement_cm"] <= worst + 1e-9
    assert sol.cycle_displacement_cm >= max(s["cycle_displacement_cm"] for s in sol.starts) - 1e-9
    assert sol.iterations["screening"] == sum(s["iterations"] for s in scr)
    sol.save(tmp_path / "sol", plot=False)
    assert cd.load_result(tmp_path / "sol").screening == tuple(scr)
