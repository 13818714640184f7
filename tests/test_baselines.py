"""The evolutionary baseline: the paper's population rule, seeding, a reduced budget that runs."""
import numpy as np

from codesign.baselines import evolutionary_baseline, paper_population
from codesign.executor import SerialExecutor
from codesign.simulate import simulate


def test_paper_population_rule():
    assert [paper_population(n) for n in (1, 4, 8, 20)] == [40, 40, 80, 100]


def test_reduced_budget_is_seeded_and_reports_its_best(reference):
    pr = reference.replace(**{"simulation.steps_per_cycle": 100})
    a = evolutionary_baseline(pr, ["design.k_minus"], generations=2, population=6, seed=3,
                              workers=1)
    b = evolutionary_baseline(pr, ["design.k_minus"], generations=2, population=6, seed=3,
                              executor=SerialExecutor())
    assert a.design == b.design and a.nfev == b.nfev == 6 * 3
    assert [h[0] for h in a.history] == [1, 2]
    best = [h[1] for h in a.history]
    assert best == sorted(best)                       # the best so far never gets worse
    # the reported fitness is the simulator's third-cycle displacement of the reported design
    res = simulate(pr.replace(**{"design.k_minus": a.design["k_minus"]}), cycles=3)
    assert np.isclose(res.cycle_displacement_cm[2], a.third_cycle_displacement_cm, rtol=1e-9)


def test_nsga2_baseline_with_a_tiny_budget_runs_and_is_seeded(reference, tmp_path, capsys):
    import json

    from codesign.baselines import nsga2_baseline
    from codesign.cli import main

    from .conftest import PROBLEMS
    pr = reference.replace(**{"simulation.steps_per_cycle": 100})
    a = nsga2_baseline(pr, ["design.k_minus"], generations=3, population=8, seed=2, workers=1)
    b = nsga2_baseline(pr, ["design.k_minus"], generations=3, population=8, seed=2,
                       executor=SerialExecutor())
    assert a.nfev == b.nfev == 8 * 3
    np.testing.assert_array_equal(a.d, b.d)
    assert np.all(np.diff(a.third_cycle_torque_cost_N2cm2) >= 0)       # sorted by ⟨T²⟩
    # the third-cycle figures are the simulator's, of the reported designs
    res = simulate(pr.replace(**{"design.k_minus": a.designs[0]["k_minus"]}), cycles=3)
    assert np.isclose(res.cycle_displacement_cm[2], a.third_cycle_displacement_cm[0], rtol=1e-9)
    rc = main(["baseline", str(PROBLEMS / "reference.yaml"), "--method", "nsga2", "--free",
               "design.k_minus", "--generations", "2", "--population", "6", "--set",
               "simulation.steps_per_cycle=100", "--set", "codesign.steps_per_cycle=100",
               "--json", "--out", str(tmp_path / "n")])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and s["nfev"] == 12 and s["hypervolume_limit_cycle"] > 0
    assert all(r["limit_cycle_converged"] for r in s["front"])


def test_hypervolume_against_a_hand_count():
    from codesign.baselines import hypervolume
    # two steps: Δx 1 over ⟨T²⟩ 10..20, Δx 2 over 20..30 (reference 0, 30)
    assert hypervolume([1.0, 2.0], [10.0, 20.0], 0.0, 30.0) == 1 * 10 + 2 * 10
    assert hypervolume([2.0, 1.0], [10.0, 20.0], 0.0, 30.0) == 2 * 20      # second dominated
    assert hypervolume([], [], 0.0, 30.0) == 0.0
    assert hypervolume([-1.0, 1.0], [5.0, 40.0], 0.0, 30.0) == 0.0          # outside the box
