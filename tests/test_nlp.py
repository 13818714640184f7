"""The periodic-cycle NLP: agreement with the simulator, gradients, optimum, failure reporting."""
import json

import casadi as ca
import numpy as np
import pytest

from codesign.cli import main
from codesign.model import params_from_problem
from codesign.nlp import CycleEquations, DesignSpace, SolveOptions, WarmStart, solve
from codesign.problem import ProblemError
from codesign.simulate import limit_cycle

from .conftest import PROBLEMS

REF = str(PROBLEMS / "reference.yaml")


UNIFORM = SolveOptions(multistart=0, free=("design.k_minus",))


@pytest.mark.parametrize("km", [47, 100, 300])
def test_fixed_design_cycle_equals_simulator_limit_cycle(reference, km):
    pr = reference.replace(**{"design.k_minus": km})
    space = DesignSpace.from_problem(pr, SolveOptions())
    eq = CycleEquations(pr, space, 400)
    lc = limit_cycle(pr, steps_per_cycle=400, tol=1e-10)
    assert lc.converged
    w0 = eq.guess_from_trajectory(lc.last.trajectory)
    # start Newton away from the simulated cycle, so the agreement is not by construction
    w, r, _, lu = eq.solve_cycle(np.zeros(0), w0 + 1e-3 * np.sin(np.arange(w0.size)))
    assert lu is not None and r <= 1e-9
    dx, T2 = eq.figures(w, eq.residual(w, np.zeros(0))[1], np.zeros(0))
    assert dx == pytest.approx(lc.cycle_displacement_cm, rel=1e-6)
    assert T2 == pytest.approx(lc.torque_cost_N2cm2, rel=1e-6)


def test_adjoint_gradient_matches_finite_differences(reference):
    pr = reference.replace(**{"design.k_minus": [100, 60, 40, 20],
                              "design.k_plus": [700, 500, 300, 100]})
    space = DesignSpace.from_problem(pr, SolveOptions(multistart=0, free=("design.k_minus", "design.k_plus")))
    eq = CycleEquations(pr, space, 200)
    d = space.start(pr)
    lc = limit_cycle(pr, steps_per_cycle=200, tol=1e-10)
    w, r, _, lu = eq.solve_cycle(d, eq.guess_from_trajectory(lc.last.trajectory))
    F, grad, _ = eq.reduced(d, w, lu)

    def figures_at(dd):
        ww, rr, _, ok = eq.solve_cycle(dd, w)
        assert ok is not None and rr <= 1e-9
        return np.array(eq.figures(ww, eq.residual(ww, dd)[1], dd))
    for j in range(space.size):
        e = np.zeros(space.size)
        e[j] = 1e-5
        fd = (figures_at(d + e) - figures_at(d - e)) / 2e-5
        for i in range(2):    # central differences: truncation ~1e-10 relative, noise ~1e-9/1e-5
            assert grad[i, j] == pytest.approx(fd[i], rel=1e-5, abs=1e-6 * abs(F[i]))


def test_weighted_hessian_is_the_weighted_sum_of_the_figures_hessians(reference):
    """IPOPT is given Σ c_i ∇²F_i from one evaluation of the Hessian blocks: the same as the
    weighted sum of the two Hessians, each of which matches central differences of the
    adjoint gradient."""
    pr = reference.replace(**{"design.k_minus": [100, 60, 40, 20],
                              "design.k_plus": [700, 500, 300, 100]})
    space = DesignSpace.from_problem(pr, SolveOptions(multistart=0,
                                                      free=("design.k_minus", "design.k_plus")))
    eq = CycleEquations(pr, space, 200)
    d = space.start(pr)
    lc = limit_cycle(pr, steps_per_cycle=200, tol=1e-10)
    w, _, _, lu = eq.solve_cycle(d, eq.guess_from_trajectory(lc.last.trajectory))
    F, grad, lam = eq.reduced(d, w, lu)
    H = eq.reduced_hessian(d, w, lu, lam)
    c = np.array([-0.7, 2.3e-3])
    Hw = eq.reduced_hessian(d, w, lu, lam, weights=c)
    assert Hw.shape == (space.size, space.size)
    ref = c[0] * H[0] + c[1] * H[1]
    assert np.allclose(Hw, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    j, eps = 5, 1e-5
    e = np.zeros(space.size)
    e[j] = eps
    g = []
    for dd in (d + e, d - e):
        ww, rr, _, l2 = eq.solve_cycle(dd, w)
        assert l2 is not None and rr <= 1e-9
        g.append(eq.reduced(dd, ww, l2)[1])
    fd = (g[0] - g[1]) / (2 * eps)
    for i in range(2):
        assert np.allclose(H[i][:, j], fd[i], rtol=1e-4, atol=1e-6 * np.abs(fd[i]).max())


def test_lagrangian_hessian_is_the_chain_rule_through_the_figures():
    """callbacks.lagrangian_hessian composes Σ (∂L/∂F_i) ∇²F_i with Jᵀ ∇²_F L J: against CasADi's
    own Hessian of the same Lagrangian written out symbolically (a cost nonlinear in F, a
    constraint, and a row linear in x)."""
    import casadi as ca
    from codesign.nlp.callbacks import Figures, lagrangian_hessian

    def figs(x):
        return np.array([np.sin(x[0]) * x[1] + x[2] ** 3, x[0] ** 2 + np.exp(x[1]) * x[2]])

    def jac(x):
        return np.array([[np.cos(x[0]) * x[1], np.sin(x[0]), 3 * x[2] ** 2],
                         [2 * x[0], np.exp(x[1]) * x[2], np.exp(x[1])]])

    def hess(x):
        H0 = np.array([[-np.sin(x[0]) * x[1], np.cos(x[0]), 0], [np.cos(x[0]), 0, 0],
                       [0, 0, 6 * x[2]]])
        H1 = np.array([[2, 0, 0], [0, np.exp(x[1]) * x[2], np.exp(x[1])],
                       [0, np.exp(x[1]), 0]])
        return np.stack([H0, H1])
    fig = Figures("toy_figures", 3, lambda x: (figs(x), jac(x)),
                  weighted_hessian=lambda x, c: np.tensordot(c, hess(x), 1))
    X, P = ca.MX.sym("x", 3), ca.MX.sym("p", 1)

    def lagrangian(F, p, sig, lam):
        return sig * (-F[0] * p[0] / ca.sqrt(F[1])) + lam[1] * F[1] ** 2
    fun, keep = lagrangian_hessian(fig, X, P, fig(X), lagrangian, 2, convexify=False)
    x = ca.SX.sym("x", 3)
    Fx = ca.vertcat(ca.sin(x[0]) * x[1] + x[2] ** 3, x[0] ** 2 + ca.exp(x[1]) * x[2])
    p, sig, lam = ca.SX.sym("p"), ca.SX.sym("s"), ca.SX.sym("l", 2)
    Lx = lagrangian(Fx, p, sig, lam) + lam[0] * (x[0] - 2 * x[2])      # the linear row
    exact = ca.Function("exact", [x, p, sig, lam], [ca.triu(ca.hessian(Lx, x)[0])])
    args = ([0.3, 0.8, 0.4], [1.7], 0.9, [5.0, -0.6])
    got, want = np.array(fun(*args)), np.array(exact(*args))
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
    assert np.abs(want).max() > 0.1


def test_uniform_optimum_agrees_with_fine_simulation_sweep(reference):
    uniform = reference
    sol = solve(reference, UNIFORM)
    assert sol.status == "Solve_Succeeded" and sol.verified and sol.success
    k_opt = sol.design["k_minus"]
    ks = np.arange(80.0, 105.01, 0.5)
    sweep = [limit_cycle(uniform.replace(**{"design.k_minus": float(k)}), steps_per_cycle=400,
                         tol=1e-10).cycle_displacement_cm for k in ks]
    best = int(np.argmax(sweep))
    assert abs(ks[best] - k_opt) <= 0.5                     # the sweep's grid spacing
    assert sol.cycle_displacement_cm >= max(sweep) - 1e-9   # no grid point beats the optimum
    assert sol.cycle_displacement_cm - max(sweep) < 1e-3    # and the sweep nearly reaches it


def test_non_converged_solve_is_reported_not_returned_as_success(reference):
    pr = reference.replace(**{"design.k_minus": 400})
    sol = solve(pr, UNIFORM.replace(ipopt={"max_iter": 1}))
    assert not sol.success
    assert sol.status != "Solve_Succeeded"
    assert sol.status in sol.message and "not an optimum" in sol.message


def test_design_space_errors(reference):
    sym = reference.replace(**{"design.spring": "symmetric", "design.k_plus": 100,
                               "design.k_minus": 100})
    with pytest.raises(ProblemError, match=r"free design\.k_plus \(k_minus follows it\)"):
        DesignSpace.from_problem(sym, SolveOptions(multistart=0, free=("design.k_minus",)))
    with pytest.raises(ProblemError, match=r"design\.spring asymmetric can free only design\.k_plus, "
                                           r"design\.k_minus, design\.damping"):
        DesignSpace.from_problem(reference, SolveOptions(multistart=0, free=("design.theta_low_deg",)))
    with pytest.raises(ProblemError, match=r"codesign\.free\[0\]: must be one of"):
        SolveOptions(multistart=0, free=["design.stiffness"])
    with pytest.raises(ProblemError, match=r"codesign\.bounds\.design\.k_minus\[1\]"):
        SolveOptions(bounds={"design.k_minus": [0, 900]})
    with pytest.raises(ProblemError, match=r"codesign\.objective: must be one of max_displacement, "
                                           r"min_torque_cost, "):
        SolveOptions(objective="fastest")
    with pytest.raises(ProblemError, match=r"codesign\.free: solver settings are not part"):
        reference.replace(**{"codesign.free": ["design.k_minus"]})


def test_per_joint_free_field_and_scaling(reference):
    pr = reference.replace(**{"design.k_minus": [700, 47, 28, 12]})
    space = DesignSpace.from_problem(pr, free=("design.k_minus",))
    assert space.names == ("k_minus[0]", "k_minus[1]", "k_minus[2]", "k_minus[3]")
    d = space.start(pr)
    np.testing.assert_allclose(space.value(d), [700, 47, 28, 12])
    np.testing.assert_allclose(space.p_of(d), params_from_problem(pr))
    assert space.overrides(d) == {"design.k_minus": [700.0, 47.0, 28.0, 12.0]}


def test_solve_cli_json_solution_and_warm_start(tmp_path, capsys):
    out = tmp_path / "s"
    rc = main(["solve", REF, "--free", "design.k_minus", "--json", "--out", str(out)])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    for key in ("status", "success", "verified", "design", "cycle_displacement_cm",
                "torque_cost_N2cm2", "verification", "iterations", "wall_time_s"):
        assert key in s
    assert s["status"] == "Solve_Succeeded" and s["verified"]
    assert len(s["design_full"]["k_plus"]) == 4 and len(s["design_full"]["k_minus"]) == 4
    assert {"cycle.csv", "solution.json", "solution.npz", "solve.png"} <= {
        p.name for p in out.iterdir()}
    warm = WarmStart.load(out)
    assert warm.space_names == ("k_minus",) and warm.steps_per_cycle == 400
    rc = main(["solve", REF, "--free", "design.k_minus", "--set", "body.drag_N=2", "--multistart", "0",
               "--warm-start", str(out / "solution.npz"), "--json", "--out", str(tmp_path / "w")])
    assert rc == 0
    s2 = json.loads(capsys.readouterr().out)
    assert s2["status"] == "Solve_Succeeded" and s2["verified"]
    assert s2["starts"][0]["from"] == "warm start"


def test_warm_start_must_match_free_variables(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["solve", REF, "--free", "design.k_minus", "--multistart", "0", "--out",
                 str(out)]) == 0
    rc = main(["solve", REF, "--set", "design.k_minus=[100,100,100,100]", "--multistart", "0",
               "--free",
               "design.k_minus", "--warm-start", str(out), "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 2 and "warm start" in err and not (tmp_path / "x").exists()


def test_solve_requires_free_variables(tmp_path, capsys):
    assert main(["solve", REF, "--set", "codesign.free=[]", "--out", str(tmp_path / "o")]) == 2
    assert "codesign.free: nothing to choose" in capsys.readouterr().err


def test_exported_residual_matches_in_memory(reference, tmp_path, capsys):
    assert main(["inspect", REF, "--free", "design.k_minus", "--export", str(tmp_path / "e"),
                 "--json", "--out", str(tmp_path / "i")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["nlp"]["variables"] == 5 * 401 + 5 * 400 + 1
    assert report["nlp"]["constraints"] == 1 + 2 * 5 * 400 + 4
    assert report["nlp"]["jacobian"]["nnz"] > 0 and (tmp_path / "i" / "sparsity.png").exists()
    loaded = ca.Function.load(str(tmp_path / "e" / "residual.casadi"))
    from codesign.model import build_model
    mem = build_model(reference).residual
    rng = np.random.default_rng(0)
    p = params_from_problem(reference)
    for _ in range(5):
        args = (rng.normal(size=5), rng.normal(size=5) * 5, rng.uniform(0, 3), 5.4, p)
        np.testing.assert_array_equal(np.asarray(loaded(*args)), np.asarray(mem(*args)))
    assert "casadi_f0" in (tmp_path / "e" / "model.c").read_text() or \
        "residual" in (tmp_path / "e" / "model.c").read_text()


def test_symmetric_family_frees_one_stiffness_per_joint(reference):
    sym = reference.replace(**{"design.spring": "symmetric", "design.k_plus": [100.0] * 4,
                               "design.k_minus": [100.0] * 4})
    space = DesignSpace.from_problem(sym, SolveOptions(multistart=0, free=("design.k_plus",)))
    d = space.scaled([50.0, 60.0, 70.0, 80.0])
    ov = space.overrides(d)
    assert ov["design.k_minus"] == ov["design.k_plus"] == [50.0, 60.0, 70.0, 80.0]
    assert sym.replace(**ov).joint_values("k_minus") == (50.0, 60.0, 70.0, 80.0)


def test_changed_bounds_do_not_reuse_a_stale_solver(reference):
    a = solve(reference, UNIFORM)
    b = solve(reference, UNIFORM.replace(bounds={"design.k_minus": [0, 80]}))
    assert a.success and b.success
    assert a.design["k_minus"] == pytest.approx(92.48, abs=0.05)
    assert b.design["k_minus"] == pytest.approx(80.0, abs=1e-3)     # the new upper bound is active


def test_verified_covers_the_time_step(reference):
    """20 steps per cycle: the NLP's own grid agrees with itself, but half the step moves Δx by
    19 %: NOT verified, with both figures; at 400 steps the change is within 2 %."""
    coarse = solve(reference, UNIFORM.replace(steps_per_cycle=20))
    half = coarse.verification.at_half_step
    assert coarse.status == "Solve_Succeeded" and not coarse.verified and not coarse.success
    assert half["steps_per_cycle"] == 40 and half["rel_diff_displacement"] > 0.1
    assert "at half the time step (40 steps/cycle)" in coarse.message
    assert coarse.verification.from_straight["rel_diff_displacement"] < 1e-6   # own grid: agrees
    fine = solve(reference, UNIFORM)
    assert fine.verified and fine.verification.at_half_step["rel_diff_displacement"] < 0.02


def test_an_unreachable_constraint_is_said_in_numbers(reference):
    """Δx ≥ 4 cm/cycle with one uniform k−: the best reachable is 3.956."""
    sol = solve(reference, UNIFORM.replace(objective="min_torque_cost", min_displacement_cm=4.0))
    assert not sol.success and sol.status != "Solve_Succeeded"
    assert "The constraint Δx ≥ 4 cm/cycle was not met: the largest Δx reached by any start " \
           "is 3.9555" in sol.message


def test_cycle_lu_solves_the_jacobian_and_its_transpose(reference):
    """The reused column ordering (CycleEquations.factor) gives the same solves as SuperLU on
    the Jacobian itself, for one and several right-hand sides, plain and transposed."""
    import scipy.sparse.linalg as spla
    pr = reference.replace(**{"design.k_minus": [100, 60, 40, 20]})
    space = DesignSpace.from_problem(pr, SolveOptions(multistart=0, free=("design.k_minus",)))
    eq = CycleEquations(pr, space, 200)
    d = space.start(pr)
    lc = limit_cycle(pr, steps_per_cycle=200, tol=1e-8)
    w = eq.guess_from_trajectory(lc.last.trajectory)
    rng = np.random.default_rng(1)
    for shift in (0.0, 1e-2):                 # two matrices of one pattern: one ordering
        J = eq.jacobian(w + shift * rng.standard_normal(w.size), d)[2]
        lu, ref = eq.factor(J), spla.splu(J)
        b = rng.standard_normal((J.shape[0], 3))
        for trans in ("N", "T"):
            A = J if trans == "N" else J.T
            for rhs in (b[:, 0], b):
                x = lu.solve(rhs, trans=trans)
                assert x.shape == rhs.shape
                assert np.allclose(A @ x, rhs, atol=1e-9)
                assert np.allclose(x, ref.solve(rhs, trans=trans), rtol=1e-9, atol=1e-12)


def test_convexified_hessian_flips_negative_curvature_only():
    from codesign.nlp.callbacks import Convexified
    conv = Convexified("conv_test", 3)
    Q = np.linalg.qr(np.random.default_rng(0).standard_normal((3, 3)))[0]
    H_pd = Q @ np.diag([1.0, 2.0, 5.0]) @ Q.T
    assert np.array_equal(conv(ca.DM(H_pd)).full(), H_pd)          # untouched, to the bit
    H = Q @ np.diag([-4.0, 2.0, 5.0]) @ Q.T
    out = conv(ca.DM(H)).full()
    assert np.allclose(out, Q @ np.diag([4.0, 2.0, 5.0]) @ Q.T)
    assert np.allclose(np.linalg.eigvalsh(out), [2.0, 4.0, 5.0])


def test_fallback_simulates_few_cycles_before_newton(reference):
    """A trial design's fallback tries Newton after PROBE_CYCLES simulated cycles, not only once
    the simulated cycle repeats (k− 100 → 60: enough), else corrects the cycle start by
    shooting (100 → 20 and → 5: a few cycles where simulating until the cycle repeats takes
    20 and 40); either way the cycle it returns is the simulator's limit cycle."""
    from codesign.nlp.feasible_path import FeasiblePath
    pr = reference.replace(**{"design.k_minus": 100})
    space = DesignSpace.from_problem(pr, UNIFORM)
    eq = CycleEquations(pr, space, 200)
    lc = limit_cycle(pr, steps_per_cycle=200, tol=1e-8)
    red = FeasiblePath(eq, eq.guess_from_trajectory(lc.last.trajectory), pr)
    y0 = eq.layout.Y(red.anchors[0][1])[0]
    for km in (60.0, 20.0, 5.0):
        before = red.fallback_cycles
        d = space.scaled([km])
        w, lu = red._by_simulation(d, y0)
        assert lu is not None
        other = pr.replace(**{"design.k_minus": km})
        settle = limit_cycle(other, steps_per_cycle=200, y0=y0, tol=1e-6)   # the old fallback
        used = red.fallback_cycles - before
        if km == 60.0:
            assert used == FeasiblePath.PROBE_CYCLES < settle.cycles
        else:                                 # the probe's Newton failed: shooting
            assert FeasiblePath.PROBE_CYCLES < used <= (FeasiblePath.PROBE_CYCLES
                                                        + FeasiblePath.SHOOTING_ITER)
            assert 3 * used < settle.cycles
        ref = limit_cycle(other, steps_per_cycle=200, tol=1e-10)
        dx, _ = eq.figures(w, eq.residual(w, d)[1], d)
        assert dx == pytest.approx(ref.cycle_displacement_cm, rel=1e-6)
    assert red.fallbacks == 3


def test_newton_gives_up_at_once_on_a_predictor_far_from_the_cycle(reference):
    """solve_cycle(give_up=r): a start whose residual exceeds r costs one residual evaluation,
    no Jacobian and no Newton iteration, and returns no factors; below r Newton runs as
    before."""
    pr = reference.replace(**{"design.k_minus": 100})
    space = DesignSpace.from_problem(pr, UNIFORM)
    eq = CycleEquations(pr, space, 200)
    lc = limit_cycle(pr, steps_per_cycle=200, tol=1e-8)
    w0 = eq.guess_from_trajectory(lc.last.trajectory)
    d = space.scaled([97.0])
    r0 = np.max(np.abs(eq.residual(w0, d)[0]))
    jacobians = []
    full = eq._jacobian
    eq._jacobian = lambda *a: jacobians.append(1) or full(*a)
    w, r, it, lu = eq.solve_cycle(d, w0, give_up=0.5 * r0)
    assert lu is None and it == 0 and r == r0 and np.array_equal(w, w0)
    assert not jacobians
    w, r, it, lu = eq.solve_cycle(d, w0, give_up=2 * r0)
    assert lu is not None and it > 0 and r <= 1e-9


def test_an_exception_in_an_evaluation_is_raised_not_taken_for_a_hard_trial(reference,
                                                                               monkeypatch):
    """CasADi turns an exception in a callback into a failed evaluation, after which IPOPT
    shortens its step and may well report success: the solve must raise it instead."""
    calls = []
    real = CycleEquations.reduced_hessian

    def buggy(self, *args):
        calls.append(1)
        if len(calls) == 2:
            raise ZeroDivisionError("a bug in the Hessian")
        return real(self, *args)
    monkeypatch.setattr(CycleEquations, "reduced_hessian", buggy)
    with pytest.raises(RuntimeError, match="ZeroDivisionError: a bug in the Hessian"):
        solve(reference, UNIFORM)
    monkeypatch.setattr(CycleEquations, "reduced_hessian", real)
    sol = solve(reference, UNIFORM)           # the next solve starts clean
    assert sol.success and sol.verified


def test_another_periodic_cycle_is_named_not_taken_for_a_time_step_error():
    """The NLP's cycle repeats from its own state (a) but the straight start settles on another
    (b): the message says the design has another periodic cycle, and reads the half step (c)
    against (b), whose cycle it re-simulates — here within 2 %, so the step is not blamed."""
    from codesign.nlp.verify import _failure_parts
    a = {"success": True, "message": "", "cycle_displacement_cm": 1.6267,
         "torque_cost_N2cm2": 1390.7, "rel_diff_displacement": 1e-12, "rel_diff_torque_cost": 1e-12}
    b = {"success": True, "message": "cycle repeated after 75 cycles",
         "cycle_displacement_cm": -0.2328, "torque_cost_N2cm2": 1826.2,
         "rel_diff_displacement": 1.143, "rel_diff_torque_cost": 0.313}
    c = {"success": True, "message": "", "steps_per_cycle": 800, "cycle_displacement_cm": -0.2310,
         "torque_cost_N2cm2": 1830.0, "rel_diff_displacement": 1.142, "rel_diff_torque_cost": 0.316}
    parts = _failure_parts(a, b, c, (True, False, False), 1.6267, 1390.7, 0.02, 0.01)
    assert len(parts) == 2
    assert "another periodic cycle" in parts[0] and "-0.2328 cm vs NLP 1.6267 cm" in parts[0]
    assert "-0.2310 cm against -0.2328 cm" in parts[1] and "not the cause" in parts[1]
    assert "too coarse" not in " ".join(parts) and "Floquet" not in parts[0]
    stable = dict(a, max_abs_floquet_multiplier=0.691)
    parts = _failure_parts(stable, b, c, (True, False, False), 1.6267, 1390.7, 0.02, 0.01)
    assert "the NLP's cycle is stable, largest Floquet multiplier 0.691" in parts[0]
    parts = _failure_parts(dict(a, max_abs_floquet_multiplier=1.7), b, c, (True, False, False),
                           1.6267, 1390.7, 0.02, 0.01)
    assert "unstable, largest Floquet multiplier 1.7" in parts[0]
    parts = _failure_parts(dict(a, max_abs_floquet_multiplier=None), b, c, (True, False, False),
                           1.6267, 1390.7, 0.02, 0.01)
    assert "its stability is not known" in parts[0]
    c_far = dict(c, cycle_displacement_cm=-0.2063)            # 11 % from (b): the step matters
    parts = _failure_parts(a, b, c_far, (True, False, False), 1.6267, 1390.7, 0.02, 0.01)
    assert "too coarse for it too" in parts[1]
    # the same half-step figures with (b) agreeing with the NLP: read against the NLP's, as before
    b_ok = dict(b, cycle_displacement_cm=1.6270, torque_cost_N2cm2=1390.0,
                rel_diff_displacement=2e-4, rel_diff_torque_cost=5e-4)
    parts = _failure_parts(a, b_ok, c, (True, True, False), 1.6267, 1390.7, 0.02, 0.01)
    assert len(parts) == 1 and "the time step is too coarse" in parts[0]
    assert "another periodic cycle" not in parts[0]


def test_floquet_multiplier_is_the_rate_a_perturbation_decays_per_cycle():
    """A soft asymmetric design (the straight-start cycle of a front point's design, N = 200):
    the largest |Floquet multiplier| by central differences of one cycle equals the measured
    per-cycle decay of a small perturbation of the joint angles (0.8035 here)."""
    from codesign.nlp.verify import floquet_max_abs
    from codesign.problem import load_problem
    from codesign.simulate import simulate
    pr = load_problem(PROBLEMS / "reference.yaml", [
        "design.spring=asymmetric", "design.k_plus=[70.123,1.934,526.745,4.596]",
        "design.k_minus=[21.87,19.834,6.002,13.209]"])
    N = 200
    lc = limit_cycle(pr, steps_per_cycle=N, max_cycles=300, tol=1e-10)
    assert lc.converged
    y0 = lc.last.trajectory.y[-N - 1].copy()
    y0[0] = 0.0
    mu = floquet_max_abs(pr, N, None, y0)
    y = y0.copy()
    y[1:] += 1e-4
    on, off = (simulate(pr, steps_per_cycle=N, cycles=6, y0=s).trajectory.y for s in (y0, y))
    dev = [np.linalg.norm(off[k * N][1:] - on[k * N][1:]) for k in (5, 6)]
    assert 0.5 < mu < 1 and abs(dev[1] / dev[0] - mu) < 1e-3 * mu


def test_one_compiled_step_serves_every_grid_with_the_bits_of_casadis_map(reference,
                                                                         tmp_path, monkeypatch):
    """compile.native_map: the step's C and an n-step loop, one library for every grid, equal
    bit for bit to CasADi's map compiled for the grid (per-step and broadcast inputs alike)."""
    from codesign.compile import cache_dir, native, native_map
    from codesign.nlp.cycle import _CycleFunctions
    cf = _CycleFunctions(reference, DesignSpace.from_problem(reference, UNIFORM), 20)
    monkeypatch.setenv("CODESIGN_CACHE", str(tmp_path))         # count this test's libraries
    rng = np.random.default_rng(3)
    for f in (cf.step, cf.step_jac):
        for N in (20, 40):
            args = [rng.normal(size=(f.size1_in(i), f.size2_in(i) * N)) for i in range(f.n_in())]
            args[3] = rng.normal(size=f.size1_in(3))                # p: the same at every step
            got = native_map(f, N)(*args)
            assert [g.shape for g in got] == [(f.size1_out(i), f.size2_out(i) * N)
                                              for i in range(f.n_out())]
            if N == 20:
                for x, y in zip(native(f.map(N))(*args), got):
                    assert np.array_equal(x, y)
            else:                             # 40 steps = the two halves' 20 steps each
                halves = [native_map(f, 20)(*[a if a.ndim == 1 else
                                              np.hsplit(a, 2)[h] for a in args]) for h in (0, 1)]
                for j, g in enumerate(got):
                    assert np.array_equal(g, np.hstack([halves[0][j], halves[1][j]]))
    libs = sorted(q.name.rsplit("_", 1)[0] for q in cache_dir().glob("map_cycle_step*.so"))
    assert libs == ["map_cycle_step", "map_cycle_step_jac"]       # one of each for both grids


def test_grid_constants_become_run_time_values_with_the_same_bits(tmp_path, monkeypatch):
    """A step function whose C carries the grid as constants (as the Hessian blocks do: CasADi
    folds N h/T and 1/N): one library for two grids, each with the bits of its own C, found
    again without the variant; a variant that differs in more than constants gets its own
    library per grid, also exact."""
    from codesign.compile import cache_dir, native, native_map
    monkeypatch.setenv("CODESIGN_CACHE", str(tmp_path))
    x, h, c = (ca.SX.sym(s) for s in ("x", "h", "c"))

    def blocks(n):
        ell = c * ca.sin(x) ** 2 / n * (n * h / 0.7)
        return ca.Function("grid_blocks", [x, h, c],
                           [ca.densify(ca.hessian(ell, ca.vertcat(x, h))[0])])
    rng = np.random.default_rng(5)
    for n in (20, 40, 20):
        args = [rng.normal(size=(1, n)) for _ in range(3)]
        got = native_map(blocks(n), n, variant=lambda: blocks(n + 2))(*args)
        assert np.array_equal(got[0], native(blocks(n).map(n))(*args)[0])
    assert len(list(cache_dir().glob("map_grid_blocks_*.so"))) == 1
    assert len(list(cache_dir().glob("map_grid_blocks_*.json"))) == 2     # one per grid's C
    monkeypatch.setenv("CODESIGN_CACHE", str(tmp_path / "other"))
    other = ca.Function("grid_blocks", [x, h, c], [ca.densify(ca.cos(x) * h)])   # not constants
    args = [rng.normal(size=(1, 20)) for _ in range(3)]
    for _ in range(2):                    # the second time from the remembered decision
        got = native_map(blocks(20), 20, variant=lambda: other)(*args)
        assert np.array_equal(got[0], native(blocks(20).map(20))(*args)[0])
    assert not list(cache_dir().glob("map_grid_blocks_*.so"))
    assert len(list(cache_dir().glob("map20_grid_blocks_*.so"))) == 1   # this grid's own
