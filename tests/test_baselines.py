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
