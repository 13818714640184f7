"""The public API: results read back equal to what was written, registries that list their
names, extension points that need no other change, and the examples a researcher copies."""
import json
import subprocess
import sys

import numpy as np
import pytest

import codesign as cd
from codesign.cache import Cache
from codesign.cli import main
from codesign.executor import SerialExecutor
from codesign.nlp import objectives
from codesign.simulate import limit_cycle

from .conftest import PROBLEMS, ROOT

REF = str(PROBLEMS / "reference.yaml")
UNIFORM = cd.SolveOptions(multistart=0, free=("design.k_minus",), steps_per_cycle=200)


def _json(path):
    return json.loads(path.read_text())


def _as_written(summary: dict) -> dict:
    """A summary as JSON writes it (NaN → null, tuples → lists)."""
    from codesign.results import to_json
    return json.loads(to_json(summary))


def test_public_names_are_at_the_top_level():
    for name in ("load_problem", "simulate", "solve", "pareto_front", "load_result",
                 "SolveOptions", "WarmStart", "Problem", "ProblemError", "OBJECTIVES"):
        assert hasattr(cd, name), name


def test_load_result_of_a_simulate_bundle(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", REF, "--set", "simulation.cycles=3", "--out", str(out)]) == 0
    res = cd.load_result(out)
    assert isinstance(res, cd.SimulationResult)
    assert _as_written(res.summary()) == _json(out / "summary.json")
    fresh = cd.simulate(cd.load_problem(REF, ["simulation.cycles=3"]))
    np.testing.assert_array_equal(res.trajectory.x, fresh.trajectory.x)   # full precision
    np.testing.assert_array_equal(res.trajectory.v[1:], fresh.trajectory.v[1:])
    assert res.problem == fresh.problem


def test_load_result_of_a_solve_bundle_and_its_warm_start(tmp_path, capsys):
    out = tmp_path / "sol"
    assert main(["solve", REF, "--set", "codesign.steps_per_cycle=200", "--multistart", "2",
                 "--out", str(out)]) == 0
    sol = cd.load_result(out)
    assert isinstance(sol, cd.CycleSolution) and sol.success
    assert _as_written(sol.summary()) == _json(out / "solution.json")
    assert sol.options == cd.load_options(REF, ["codesign.steps_per_cycle=200",
                                                "codesign.multistart=2"])
    assert len(sol.starts) == 3 and sum(s["won"] for s in sol.starts) == 1
    assert sum(o["starts"] for o in sol.optima) == 3         # every start is in an optimum
    again = cd.solve(sol.problem, sol.options, warm_start=sol.warm_start)
    assert again.success and again.iterations["total"] <= 2
    assert again.cycle_displacement_cm == pytest.approx(sol.cycle_displacement_cm, rel=1e-8)


def test_load_result_of_a_pareto_bundle(tmp_path, capsys):
    out = tmp_path / "front"
    main(["pareto", REF, "--points", "3", "--set", "codesign.steps_per_cycle=200", "--set",
          "codesign.multistart=0", "--no-plot",
          "--out", str(out)])
    front = cd.load_result(out)
    assert isinstance(front, cd.ParetoFront) and len(front.points) == 3
    assert _as_written(front.summary()) == _json(out / "pareto.json")
    assert not (out / "pareto.png").exists()                        # --no-plot


def test_load_result_of_something_else_is_a_clear_error(tmp_path):
    with pytest.raises(cd.ProblemError, match=r"not a codesign result folder"):
        cd.load_result(tmp_path)


def test_every_result_saves_and_plots(tmp_path, reference):
    import matplotlib.pyplot as plt
    from codesign import plots
    sim = cd.simulate(reference, cycles=2)
    sim.save(tmp_path / "s", plot=False)
    assert cd.load_result(tmp_path / "s").summary()["net_displacement_cm"] == \
        sim.net_displacement_cm
    sol = cd.solve(reference, UNIFORM)
    fig, axs = plt.subplots(1, 3)
    assert plots.plot_simulation(sim, ax=axs[0]) is axs[0]
    assert plots.plot_solution(sol, ax=axs[1]) is axs[1]
    front = cd.pareto_front(reference, UNIFORM, points=2)
    assert plots.plot_front(front, ax=axs[2]) is axs[2]
    plt.close(fig)


def test_unknown_names_list_the_registered_ones(reference):
    with pytest.raises(ValueError, match=r"objective: must be one of max_displacement, "
                                         r"min_torque_cost, max_displacement_within_budget"):
        objectives.get("fastest")
    with pytest.raises(cd.ProblemError, match=r"medium\.law: must be one of granular, viscous, "
                                              r"got 'sand'"):
        reference.replace(**{"medium.law": "sand"})
    with pytest.raises(cd.ProblemError, match=r"design\.spring: must be one of asymmetric, "
                                              r"symmetric, hard_stop, got 'bouncy'"):
        reference.replace(**{"design.spring": "bouncy"})


def test_a_nonlinear_objective_is_one_registry_entry(reference):
    """Δx/√⟨T²⟩ is registered as one entry; its optimum is a local maximum of the simulated
    limit cycle's Δx/√⟨T²⟩ (neighbours ±2 N·cm/rad are lower)."""
    opts = UNIFORM.replace(objective="max_displacement_per_sqrt_torque")
    assert opts.objective_entry.needs_torque_sum()          # nonlinear in ⟨T²⟩: running sum
    sol = cd.solve(reference, opts)
    assert sol.success, sol.message
    k = sol.design["k_minus"]

    def eff(km):
        lc = limit_cycle(reference.replace(**{"design.k_minus": km}), steps_per_cycle=200,
                         tol=1e-10)
        return lc.cycle_displacement_cm / np.sqrt(lc.torque_cost_N2cm2)
    best = sol.cycle_displacement_cm / np.sqrt(sol.torque_cost_N2cm2)
    assert best == pytest.approx(eff(k), rel=1e-6)
    assert eff(k - 2) < best and eff(k + 2) < best


def test_constrained_forms_hold_their_constraint(reference):
    sol = cd.solve(reference, UNIFORM.replace(objective="min_torque_cost",
                                              min_displacement_cm=3.5))
    assert sol.objective == "min_torque_cost_for_displacement" and sol.success
    assert sol.cycle_displacement_cm >= 3.5 - 1e-6
    assert sol.cycle_displacement_cm == pytest.approx(3.5, abs=1e-4)     # active at the optimum


def test_options_replace_drops_a_constraint_the_new_objective_does_not_use():
    o = cd.SolveOptions(multistart=0, free=("design.k_minus",), torque_budget_N2cm2=8000)
    assert o.objective == "max_displacement_within_budget"
    assert o.replace(objective="min_torque_cost").torque_budget_N2cm2 is None
    with pytest.raises(cd.ProblemError, match=r"codesign\.torque_budget_N2cm2: required by "
                                              r"objective max_displacement_within_budget"):
        cd.SolveOptions(objective="max_displacement_within_budget")


def test_the_cache_is_bounded_and_explicit():
    c = Cache(maxsize=2)
    for i in range(5):
        assert c.get(i, lambda i=i: i * i) == i * i
    assert len(c) == 2 and c.misses == 5
    assert c.get(4, lambda: None) == 16 and c.hits == 1


def test_multistart_on_an_executor_matches_in_process(reference):
    opts = UNIFORM.replace(multistart=2, seed=1)
    a = cd.solve(reference, opts)
    b = cd.solve(reference, opts, executor=SerialExecutor())
    assert a.success and b.success and len(a.starts) == len(b.starts) == 3
    for sa, sb in zip(a.starts, b.starts):
        assert sa["design"]["k_minus"] == pytest.approx(sb["design"]["k_minus"], abs=1e-5)
    assert a.cycle_displacement_cm == pytest.approx(b.cycle_displacement_cm, rel=1e-9)


@pytest.mark.parametrize("script,args", [
    ("inspect_model.py", []),
    ("warm_started_solves.py", ["--drags", "0,2", "--steps", "100", "--multistart", "0"]),
    ("pareto_front.py", ["--points", "3", "--steps", "100", "--multistart", "0"]),
])
def test_examples_run(tmp_path, script, args):
    out = ["--out", str(tmp_path / "out")] if script != "warm_started_solves.py" else []
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / script), *args, *out],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    if script == "inspect_model.py":
        assert "largest difference: 0.0e+00" in proc.stdout
    if script == "warm_started_solves.py":
        rows = [ln.split() for ln in proc.stdout.splitlines()[1:]]
        assert len(rows) == 2 and all("Solve_Succeeded" in " ".join(r) for r in rows)
        assert int(rows[1][2]) < int(rows[1][1])        # warm takes fewer iterations than cold
    if script == "pareto_front.py":
        assert (tmp_path / "out" / "overlay.png").stat().st_size > 10000


def test_a_given_start_that_repeats_an_earlier_one_is_run_once(reference):
    """A hole retry passes a neighbour's design and the end's optima, which may be the same
    design: a repeat of an earlier given start is not run twice. The problem's own design is
    started otherwise (from its straight-start limit cycle), so a given start equal to it runs."""
    msgs = []
    sol = cd.solve(reference, UNIFORM, starts=[{"k_minus": 100.0}, {"k_minus": 60.0},
                                               {"k_minus": 60.0}, {"k_minus": 60.0 + 1e-4}],
                   progress=msgs.append, executor=SerialExecutor())
    assert [s["from"] for s in sol.starts] == ["start", "given", "given", "given"]
    assert np.allclose([s["start"]["k_minus"] for s in sol.starts],
                       [100.0, 100.0, 60.0, 60.0 + 1e-4], rtol=0, atol=1e-9)
    assert msgs.count("a given start repeats an earlier given start: not run twice") == 1
