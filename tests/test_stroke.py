"""The stroke shapes: the triangle with power_fraction ½ is the paper's stroke to round-off, a
spline runs in the simulator, and strokes outside the motor's and body's limits are refused."""
import numpy as np
import pytest

import codesign as cd
from codesign.model.stroke import spline_basis, stroke_at_phase, stroke_grid
from codesign.validate import ProblemError

from .conftest import PROBLEMS

REF = PROBLEMS / "reference.yaml"


def test_triangle_with_power_fraction_one_half_is_the_paper_stroke(reference):
    t, phi = stroke_grid(reference, 400, 3)
    phase = np.mod(np.arange(len(t)), 400) / 400
    assert np.array_equal(phi, np.pi * (1 - np.abs(1 - 2 * phase)))
    again = reference.replace(**{"stroke.power_fraction": 0.5000000001})
    assert np.allclose(stroke_grid(again, 400, 1)[1], stroke_grid(reference, 400, 1)[1],
                       atol=1e-8)
    r = cd.simulate(reference)
    assert r.net_displacement_cm == pytest.approx(41.205, abs=5e-4)     # the documented figure


def test_power_fraction_moves_the_reversal_onto_a_grid_point(reference):
    """f ≠ ½: N/2 steps on the power stroke, N/2 on the recovery; the reversal is grid point N/2
    at t = f T, every step turns by A/(N/2), and each rate is A/(f T) or −A/((1 − f) T)."""
    from codesign.model.stroke import cycle_grid
    pr = reference.replace(**{"stroke.power_fraction": 0.3})
    T = pr.stroke.period_s
    t, phi = cycle_grid(pr.stroke, 400)
    assert np.argmax(phi) == 200 and phi[200] == np.pi and t[200] == 0.3 * T and t[-1] == T
    rates = np.diff(phi) / np.diff(t)
    assert np.allclose(rates[:200], np.pi / (0.3 * T), rtol=1e-12)
    assert np.allclose(rates[200:], -np.pi / (0.7 * T), rtol=1e-12)
    tt, pp = stroke_grid(pr, 400, 3)
    assert np.allclose(tt[400:801] - T, t, rtol=0, atol=1e-12) and np.array_equal(pp[400:801], phi)
    assert np.allclose(pp, stroke_at_phase(pr.stroke, np.mod(tt / T, 1.0)), atol=1e-12)


def test_the_figures_are_smooth_in_the_power_fraction(reference):
    """On a uniform grid the limit cycle's Δx zigzagged by 0.035 cm/cycle between f = 0.345 and
    0.355 (the reversal between grid points); on the reversal-aligned grid it is a straight
    line there to 1e-5 cm/cycle."""
    from codesign.simulate import limit_cycle
    fs = np.linspace(0.345, 0.355, 5)
    dx = [limit_cycle(reference.replace(**{"stroke.power_fraction": float(f)}),
                      steps_per_cycle=400, tol=1e-9).cycle_displacement_cm for f in fs]
    line = np.polyval(np.polyfit(fs, dx, 1), fs)
    assert np.max(np.abs(dx - line)) < 1e-5


def test_power_fraction_as_a_design_variable(reference):
    """--free stroke.power_fraction at the fixed design: the reduced gradient and Hessian agree
    with central differences, and both objectives end at least as good as the triangle (f = ½,
    the start), within the rate limit's bounds [0.25, 0.75]."""
    from codesign.nlp import SolveOptions
    from codesign.nlp.cycle import CycleEquations
    from codesign.nlp.design import DesignSpace
    from codesign.simulate import limit_cycle
    pr = reference.replace(**{"stroke.power_fraction": 0.35})
    space = DesignSpace.from_problem(pr, SolveOptions(free=("stroke.power_fraction",)))
    assert np.allclose([space.lo[0], space.hi[0]], [0.25, 0.75], rtol=1e-12)
    eq = CycleEquations(pr, space, 400)
    d = space.start(pr)
    lc = limit_cycle(pr, steps_per_cycle=400, tol=1e-9)
    w, _, _, lu = eq.solve_cycle(d, eq.guess_from_trajectory(lc.last.trajectory))
    F, g, lam = eq.reduced(d, w, lu)
    assert F[0] == pytest.approx(lc.cycle_displacement_cm, rel=1e-9)
    assert F[1] == pytest.approx(lc.torque_cost_N2cm2, rel=1e-9)
    H = eq.reduced_hessian(d, w, lu, lam)
    eps, out = 1e-6, []
    for dd in (d + eps, d - eps):
        ww, _, _, l2 = eq.solve_cycle(dd, w)
        out.append(eq.reduced(dd, ww, l2))
    assert np.allclose(g[:, 0], (out[0][0] - out[1][0]) / (2 * eps), rtol=1e-5)
    assert np.allclose(H[:, :, 0], (out[0][1] - out[1][1]) / (2 * eps), rtol=1e-5)
    tri = limit_cycle(reference, steps_per_cycle=400, tol=1e-9)
    for objective, better in (("max_displacement", lambda s: s.cycle_displacement_cm >=
                               tri.cycle_displacement_cm - 1e-9),
                              ("min_torque_cost", lambda s: s.torque_cost_N2cm2 <=
                               tri.torque_cost_N2cm2 + 1e-6)):
        sol = cd.solve(reference, SolveOptions(free=("stroke.power_fraction",), multistart=0,
                                               objective=objective))
        assert sol.success and sol.verified, sol.message
        assert 0.25 - 1e-9 <= sol.design["power_fraction"] <= 0.75 + 1e-9
        assert better(sol), (objective, sol.cycle_displacement_cm, sol.torque_cost_N2cm2)


def test_the_spline_is_periodic_interpolating_and_linear_in_its_knots():
    K = 12
    B = spline_basis(K, np.arange(K) / K)
    assert np.allclose(B, np.eye(K))                                  # through the knots
    s = np.linspace(0, 1, 97)
    Bs = spline_basis(K, s)
    assert np.allclose(Bs[0], Bs[-1])                                 # periodic
    assert np.allclose(Bs.sum(axis=1), 1.0)                          # constants are kept


def test_a_spline_stroke_simulates(reference):
    K = 12
    knots = (90 - 90 * np.cos(2 * np.pi * np.arange(K) / K)).tolist()
    pr = reference.replace(**{"stroke.shape": "spline", "stroke.knots_deg": knots,
                              "simulation.cycles": 4})
    r = cd.simulate(pr)
    assert r.success and r.cycle_displacement_cm[-1] != 0
    assert r.trajectory.phi1.max() <= np.pi + 1e-9 and r.trajectory.phi1.min() >= -1e-9


@pytest.mark.parametrize("changes,match", [
    ({"stroke.shape": "spline", "stroke.knots_deg": [0, 90, 200, 90]},
     "stroke.knots_deg[2]: must be a finite number in [0, 180] deg, got 200"),
    ({"stroke.shape": "spline", "stroke.knots_deg": [0, 180, 180, 0],
      "stroke.max_rate_deg_s": 1000},
     "stroke.range_deg: the spline between its knots reach -33.75…213.8 deg, outside"),
    ({"stroke.shape": "spline", "stroke.knots_deg": [0, 180, 0, 180]},
     "stroke.max_rate_deg_s: the stroke turns at up to 935.9 deg/s, above the limit 624"),
    ({"stroke.shape": "spline", "stroke.knots_deg": [0, 90, 180]},
     "stroke.knots_deg: a spline needs a list of 4 to 64 angles"),
    ({"stroke.shape": "spline"}, "stroke.knots_deg: a spline needs a list of 4 to 64"),
    ({"stroke.knots_deg": [0, 90, 180, 90]}, "stroke.knots_deg: only for stroke.shape spline"),
    ({"stroke.amplitude_deg": 200}, "stroke.range_deg: the triangle's extremes 0 and "
                                    "amplitude_deg reach 0…200 deg, outside the range [0, 180]"),
    ({"stroke.power_fraction": 0.2}, "stroke.max_rate_deg_s: the stroke turns at up to 780"),
    ({"stroke.power_fraction": 1.2}, "stroke.power_fraction: must be a finite number in"),
    ({"stroke.range_deg": [10, 5]}, "stroke.range_deg[1]: must be"),
    ({"stroke.max_rate_deg_s": -1}, "stroke.max_rate_deg_s: must be"),
    ({"stroke.shape": "sine"}, "stroke.shape: must be one of triangle, spline"),
])
def test_strokes_outside_the_limits_are_refused(reference, changes, match):
    with pytest.raises(ProblemError) as e:
        reference.replace(**changes)
    assert match in str(e.value)


def test_a_wider_range_admits_a_wider_triangle(reference):
    pr = reference.replace(**{"stroke.range_deg": [-17, 197], "stroke.amplitude_deg": 197})
    assert pr.stroke.range_deg == (-17.0, 197.0)


def test_an_optimised_stroke_keeps_its_range_and_rate_at_every_grid_point(reference):
    """Knots free at a fixed design, with a range and a rate limit that bind: the optimum
    touches both and exceeds neither at any of the NLP's grid points (to IPOPT's tolerance)."""
    from codesign.simulate import limit_cycle
    K, N = 6, 200
    knots = (75 - 70 * np.cos(2 * np.pi * np.arange(K) / K)).tolist()
    pr = reference.replace(**{"stroke.shape": "spline", "stroke.knots_deg": knots,
                              "stroke.range_deg": [0, 150], "stroke.max_rate_deg_s": 500})
    sol = cd.solve(pr, cd.SolveOptions(free=("stroke.knots_deg",), multistart=0,
                                       steps_per_cycle=N))
    assert sol.success and sol.verified, sol.message
    kn = np.array([sol.design[f"knots_deg[{j}]"] for j in range(K)])
    phi = spline_basis(K, np.arange(N + 1) / N) @ kn                 # deg, on the NLP's grid
    rate = np.abs(np.diff(phi)) / (pr.stroke.period_s / N)
    assert phi.min() >= -1e-4 and phi.max() <= 150 + 1e-4
    assert rate.max() <= 500 * (1 + 1e-6)
    assert phi.max() > 149.9 and rate.max() > 499.9                  # both limits bind
    start = limit_cycle(pr, steps_per_cycle=N).cycle_displacement_cm
    assert sol.cycle_displacement_cm >= start - 1e-9                 # never worse than its start


def _torque_case(reference):
    K, N = 6, 200
    knots = (90 - 85 * np.cos(2 * np.pi * np.arange(K) / K)).tolist()
    pr = reference.replace(**{"stroke.shape": "spline", "stroke.knots_deg": knots})
    opts = cd.SolveOptions(free=("stroke.knots_deg",), multistart=0, steps_per_cycle=N)
    free = cd.solve(pr, opts)
    assert free.success and free.verified, free.message
    return pr, opts, free, float(np.max(np.abs(free.trajectory.torque[1:])))


def test_a_torque_limit_is_held_and_checked(reference):
    """stroke.max_torque_Ncm above the optimum's peak torque: the same optimum, its |T_k| within
    the limit at every grid point and on the re-simulated cycle (which verification checks)."""
    pr, opts, free, peak = _torque_case(reference)
    limit = 1.05 * peak
    sol = cd.solve(pr.replace(**{"stroke.max_torque_Ncm": limit}), opts)
    assert sol.success and sol.verified, sol.message
    assert np.max(np.abs(sol.trajectory.torque[1:])) <= limit * (1 + 1e-6)
    assert sol.verification.from_straight["max_abs_torque_Ncm"] <= limit * (1 + 1e-6)
    assert sol.cycle_displacement_cm == pytest.approx(free.cycle_displacement_cm, rel=1e-6)


@pytest.mark.slow
def test_a_binding_torque_limit_is_never_a_silent_success(reference):
    """A limit 10 % below the unconstrained optimum's peak: the joint NLP holds it, but from the
    feasible path's optimum (which does not) IPOPT does not converge (measured: 300 and 1000
    iterations) — the solve must say so, not return a design that breaks the limit."""
    pr, opts, free, peak = _torque_case(reference)
    limit = 0.9 * peak
    sol = cd.solve(pr.replace(**{"stroke.max_torque_Ncm": limit}), opts)
    held = np.max(np.abs(sol.trajectory.torque[1:])) <= limit * (1 + 1e-6)
    assert held or not (sol.success and sol.verified), sol.message


def test_a_stroke_solve_warm_starts_a_constrained_one(reference):
    """The stroke free, warm-started from an earlier solve into both constrained forms: each
    converges, is verified, holds its bound, and keeps the stroke inside its range and rate
    limit at every grid point (the front with the stroke free is such a chain)."""
    pr, opts, free, _ = _torque_case(reference)
    N = opts.steps_per_cycle
    for objective, key, value in (
            ("max_displacement_within_budget", "torque_budget_N2cm2",
             0.8 * free.torque_cost_N2cm2),
            ("min_torque_cost_for_displacement", "min_displacement_cm",
             0.8 * free.cycle_displacement_cm)):
        sol = cd.solve(pr, opts.replace(objective=objective, **{key: value}),
                       warm_start=free.warm_start)
        assert sol.success and sol.verified, (objective, sol.message)
        if key == "torque_budget_N2cm2":
            assert sol.torque_cost_N2cm2 <= value * (1 + 1e-6)
        else:
            assert sol.cycle_displacement_cm >= value * (1 - 1e-6)
        phi = np.rad2deg(sol.trajectory.phi1)
        rate = np.abs(np.diff(phi)) / (pr.stroke.period_s / N)
        lo, hi = pr.stroke.range_deg
        assert phi.min() >= lo - 1e-4 and phi.max() <= hi + 1e-4
        assert rate.max() <= pr.stroke.rate_limit_deg_s * (1 + 1e-6)
