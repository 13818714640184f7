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


def test_power_fraction_moves_the_reversal_and_keeps_the_sweep(reference):
    pr = reference.replace(**{"stroke.power_fraction": 0.3})
    phase = np.arange(1000) / 1000
    phi = stroke_at_phase(pr.stroke, phase)
    assert np.argmax(phi) == 300 and phi.max() == pytest.approx(np.pi)
    rates = np.diff(phi) * 1000 / pr.stroke.period_s
    assert rates[:299].max() == pytest.approx(np.pi / (0.3 * pr.stroke.period_s))
    r = cd.simulate(pr.replace(**{"simulation.cycles": 6}))
    assert r.success and r.cycle_displacement_cm[-1] == pytest.approx(3.970, abs=2e-3)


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
