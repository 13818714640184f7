"""Pareto fronts: the non-dominated filter against brute force; a small front is monotone."""
import types

import numpy as np
import pytest

from codesign import limit_cycle, load_problem
from codesign.nlp import SolveOptions
from codesign.pareto import non_dominated, pareto_front


def brute(dx, t2):
    n = len(dx)
    keep = np.ones(n, bool)
    for i in range(n):
        for j in range(n):
            if j != i and dx[j] >= dx[i] and t2[j] <= t2[i] and (dx[j] > dx[i] or t2[j] < t2[i]):
                keep[i] = False
    return keep


@pytest.mark.parametrize("case", [
    ([], []),
    ([1.0], [5.0]),
    ([1.0, 1.0], [5.0, 5.0]),                       # duplicates: neither dominates
    ([1.0, 2.0, 3.0], [3.0, 2.0, 1.0]),             # all dominated by the last
    ([3.0, 2.0, 1.0], [3.0, 2.0, 1.0]),             # a proper front
    ([1.0, 1.0, 2.0], [2.0, 1.0, 1.0]),             # ties in one coordinate
])
def test_non_dominated_cases(case):
    dx, t2 = map(np.array, case)
    np.testing.assert_array_equal(non_dominated(dx, t2), brute(dx, t2))


def test_non_dominated_random_against_brute_force():
    rng = np.random.default_rng(1)
    for _ in range(200):
        n = int(rng.integers(0, 25))
        dx = rng.integers(0, 6, n).astype(float)    # small integers: many ties and duplicates
        t2 = rng.integers(0, 6, n).astype(float)
        np.testing.assert_array_equal(non_dominated(dx, t2), brute(dx, t2))


def test_small_front_is_monotone(reference):
    opts = SolveOptions(multistart=0, free=("design.k_minus",), steps_per_cycle=200)
    front = pareto_front(reference, opts, points=5)
    dx, t2, ok, nd = front.arrays()
    assert ok.sum() >= 3, [(p.status, p.verified, p.message) for p in front.points]
    budgets = [p for p in front.points if p.success and p.verified]
    order = np.argsort([p.torque_cost_N2cm2 for p in budgets])
    d_sorted = np.array([budgets[i].cycle_displacement_cm for i in order])
    # more torque budget never gives less displacement among verified points
    assert np.all(np.diff(d_sorted) >= -1e-6 * np.abs(d_sorted).max())
    for p in front.points:
        if p.kind == "budget" and p.success:
            assert p.torque_cost_N2cm2 <= p.budget_N2cm2 * (1 + 1e-6)


def test_pareto_cli_marks_every_point(tmp_path, capsys):
    import json

    from codesign.cli import main

    from .conftest import PROBLEMS
    rc = main(["pareto", str(PROBLEMS / "reference.yaml"), "--points", "3", "--set",
               "codesign.steps_per_cycle=200", "--set", "codesign.multistart=0", "--json",
               "--out", str(tmp_path / "p")])
    s = json.loads(capsys.readouterr().out)
    assert len(s["points"]) == 3
    for p in s["points"]:
        assert {"design", "cycle_displacement_cm", "torque_cost_N2cm2", "status",
                "verified"} <= set(p)
    assert rc == (0 if all(p["success"] and p["verified"] for p in s["points"]) else 3)
    assert (tmp_path / "p" / "pareto.png").exists() and (tmp_path / "p" / "pareto.csv").exists()
    # the problem as given is on the front's figure and in its JSON, on the NLP's grid; the
    # max-Δx end, which started from it, is not worse than it
    lc = limit_cycle(load_problem(PROBLEMS / "reference.yaml"), steps_per_cycle=200)
    g, = s["references"]                   # the triangle is the problem's own stroke
    assert g["converged"] and "triangle stroke, power fraction 0.5" in g["label"]
    assert g["cycle_displacement_cm"] == pytest.approx(lc.cycle_displacement_cm, rel=1e-12)
    top = next(p for p in s["points"] if p["kind"] == "max_displacement")
    assert top["cycle_displacement_cm"] >= g["cycle_displacement_cm"]


@pytest.mark.slow
def test_fronts_quick_draws_all_families(tmp_path, capsys):
    import json

    from codesign.cli import main

    from .conftest import PROBLEMS
    assert main(["fronts", str(PROBLEMS / "reference.yaml"), "--quick", "--json", "--out",
                 str(tmp_path / "f")]) == 0
    s = json.loads(capsys.readouterr().out)
    assert set(s["fronts"]) == {"joint-wise asymmetric", "uniform asymmetric", "symmetric"}
    for points in s["fronts"].values():       # 4 asked; an exact repeat is dropped
        kinds = [p["kind"] for p in points]
        assert 2 <= len(points) <= 4 and kinds[0] == "max_displacement" and \
            kinds[-1] == "min_torque_cost"
    assert len(s["hard_stop"]) == 7 and s["reference_cycle_displacement_cm"] > 0
    assert (tmp_path / "f" / "fronts.png").stat().st_size > 10000


def test_front_has_no_duplicates_and_slack_points_are_retried():
    from codesign.pareto import ParetoPoint, _fill_holes, _without_duplicates

    def pt(dx, t2, budget, k, kind="budget"):
        return ParetoPoint(budget, kind, True, "Solve_Succeeded", True, True, dx, t2,
                           {"k_minus": k}, {}, 1, 0.1, "", start="warm")
    a, b, c = pt(4.0, 9000, None, 90.0, "max_displacement"), pt(3.0, 5600, 7700, 60.0), \
        pt(3.0, 5600, 5600, 60.0)
    kept, dropped = _without_duplicates([a, b, c])
    assert dropped == 1 and kept == [a, b]
    calls = []

    class Better:                      # what a retry returns: more Δx, at the budget
        success = verified = True
        status, message = "Solve_Succeeded", "ok"
        cycle_displacement_cm, torque_cost_N2cm2 = 3.5, 7700.0
        design, design_full = {"k_minus": 70.0}, {}
        iterations = {"total": 5}
        starts = ({"from": "given", "won": True},)

    def run(objective, budget, warm_start, starts):
        calls.append((objective, budget, list(starts)))
        return Better()
    out = _fill_holes(run, [a, b, pt(1.0, 3000, None, 20.0, "min_torque_cost")],
                      [{"k_minus": 95.0}], lambda m: None)
    assert len(calls) == 1 and calls[0][1] == 7700                # only the slack point
    assert {"k_minus": 90.0} in calls[0][2] and {"k_minus": 20.0} in calls[0][2]
    assert {"k_minus": 95.0} in calls[0][2]                        # the ends' optima too
    assert out[1].cycle_displacement_cm == 3.5 and out[1].start == "retry: given"


def test_an_unverified_slack_point_is_retried_and_a_verified_answer_replaces_it():
    """A budget point IPOPT converged at with budget to spare is a hole even when re-simulation
    did not verify it; a verified retry replaces it, with less Δx too (only verified points
    make the front), and an unverified retry does not."""
    from codesign.pareto import ParetoPoint, _fill_holes

    def pt(dx, t2, budget, k, kind="budget", verified=True):
        return ParetoPoint(budget, kind, verified, "Solve_Succeeded", verified, True, dx, t2,
                           {"k_minus": k}, {}, 1, 0.1, "", start="warm")
    top, low = pt(5.0, 6300, None, 90.0, "max_displacement"), pt(0.03, 280, None, 1.0, "min")
    hole = pt(0.09, 593, 4300, 2.0, verified=False)

    def retry(verified):
        return type("Sol", (), dict(success=verified, verified=verified,
                                    status="Solve_Succeeded", message="",
                                    cycle_displacement_cm=0.08 if verified else 4.4,
                                    torque_cost_N2cm2=4300.0, design={"k_minus": 40.0},
                                    design_full={}, iterations={"total": 5},
                                    starts=({"from": "given", "won": True},)))()
    for verified in (True, False):
        calls = []
        out = _fill_holes(lambda o, b, w, starts: calls.append(b) or retry(verified),
                          [top, hole, low], [], lambda m: None)
        assert calls == [4300]
        assert out[1].verified == verified and out[1].cycle_displacement_cm == (
            0.08 if verified else 0.09)


def test_a_point_a_neighbour_dominates_is_retried():
    from codesign.pareto import ParetoPoint, _dominated_by_neighbour

    def pt(dx, t2, budget):
        return ParetoPoint(budget, "budget", True, "Solve_Succeeded", True, True, dx, t2,
                           {"k_minus": 1.0}, {}, 1, 0.1, "")
    out = [pt(3.0, 6000, 6000), pt(3.5, 5000, 5000)]      # more budget, less Δx: a hole
    assert _dominated_by_neighbour(out, 0) and not _dominated_by_neighbour(out, 1)


def test_the_chain_warm_starts_from_converged_points_and_retries_only_unconverged(monkeypatch):
    """A budget point IPOPT converged at but re-simulation did not verify is kept as it is (a
    cold start does not change which cycle is reached from rest) and warm-starts the next budget;
    a warm solve that does not converge is retried cold."""
    from codesign import pareto

    def fake(dx, t2, status="Solve_Succeeded", verified=True, tag=""):
        return type("Sol", (), dict(
            success=status == "Solve_Succeeded" and verified, status=status, verified=verified,
            message="", cycle_displacement_cm=dx, torque_cost_N2cm2=t2,
            design={"k_minus": dx}, design_full={}, iterations={"total": 1}, starts=(),
            optima=(), warm_start=f"ws:{tag}"))()
    answers = {(None, None): fake(4.0, 5000, tag="top"),
               ("min", None): fake(0.1, 1000, verified=False, tag="low"),
               (4000.0, "ws:top"): fake(3.0, 4000, verified=False, tag="b1"),
               (3000.0, "ws:b1"): fake(2.0, 3000, status="Maximum_Iterations_Exceeded", tag="x"),
               (3000.0, None): fake(2.1, 3000, tag="b2cold"),
               (2000.0, "ws:b2cold"): fake(1.5, 2000, tag="b3")}
    calls = []

    def solve(problem, opts, warm_start=None, starts=(), **kw):
        key = ("min" if opts.objective == "min_torque_cost" else opts.torque_budget_N2cm2,
               warm_start)
        calls.append(key)
        return answers[key]
    monkeypatch.setattr(pareto, "solve", solve)
    monkeypatch.setattr(pareto, "reference_points", lambda *a: [])
    front = pareto.pareto_front(types.SimpleNamespace(name="fake"),
                                SolveOptions(free=("design.k_minus",)), 5)
    assert calls == [(None, None), ("min", None), (4000.0, "ws:top"), (3000.0, "ws:b1"),
                     (3000.0, None), (2000.0, "ws:b2cold")]
    budget = [p for p in front.points if p.kind == "budget"]
    assert [(p.cycle_displacement_cm, p.warm, p.verified) for p in budget] == [
        (3.0, True, False), (2.1, False, True), (1.5, True, True)]


def test_fronts_report_each_family_as_it_finishes(monkeypatch):
    """all_fronts' tasks are reported in the order they finish (a long run shows progress),
    and every result stays with its family's name."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from codesign import fronts
    fast_reported = threading.Event()

    def task(pair):                   # _front_task's argument: (family name, its task)
        if pair[1] == "slow":         # finishes only once the fast one has been reported
            assert fast_reported.wait(10)
        return pair[1].upper()

    def report(name, out, n):
        seen.append((name, out, n))
        if name == "b":
            fast_reported.set()
    monkeypatch.setattr(fronts, "_front_task", task)
    seen = []
    with ThreadPoolExecutor(2) as ex:
        done = fronts._as_finished(ex, [("a", "slow"), ("b", "fast")], report)
    assert seen == [("b", "FAST", 1), ("a", "SLOW", 2)]
    assert done == {"a": "SLOW", "b": "FAST"}


def test_fronts_cancel_the_unfinished_families_on_an_error():
    """A family's task that raises cancels the families not yet finished (as ``map`` does),
    and the error reaches the caller."""
    from concurrent.futures import Future

    from codesign import fronts

    class Executor:                  # a's task has failed; b's is still waiting to run
        futures = []

        def submit(self, fn, pair):
            f = Future()
            if pair[1] == "bad":
                f.set_exception(ValueError("a family failed"))
            self.futures.append(f)
            return f
    ex = Executor()
    with pytest.raises(ValueError, match="a family failed"):
        fronts._as_finished(ex, [("a", "bad"), ("b", "fine")], lambda *a: None)
    assert ex.futures[1].cancelled()
