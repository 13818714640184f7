"""Every verdict criterion on synthetic inputs: a claim just inside and just outside it."""
import numpy as np
import pytest

from codesign import verdicts as V

THETAS = np.linspace(0, -90, 19)          # 5° apart, as the full torque-cost study
KS = [10.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 150.0, 200.0]


@pytest.mark.parametrize("ours,holds", [(-35.0, True), (-25.0, True), (-40.0, False),
                                        (-20.0, False)])
def test_location_within_one_grid_step(ours, holds):
    ok, text = V.near(ours, -30.0, THETAS, "°")
    assert ok is holds and "step 5°" in text


def test_the_step_is_the_grid_step_at_our_location():
    assert V.grid_step(KS, 100.0) == 10.0
    assert V.grid_step(KS, 150.0) == 50.0          # the coarse part of the grid
    assert V.near(150.0, 100.0, KS)[0] is True     # 50 away, step 50 there
    assert V.near(90.0, 100.0, KS)[0] is True
    assert V.near(80.0, 100.0, KS)[0] is False     # 20 away, step 10 there


@pytest.mark.parametrize("ours,holds", [(1.16 * 1.0999, True), (1.16 * 0.9001, True),
                                        (1.16 * 1.1001, False), (1.16 * 0.8999, False),
                                        (float("nan"), False)])
def test_ratio_within_ten_percent(ours, holds):
    assert V.ratio_within(ours, 1.16, 0.10, "Δx/Δx_ref")[0] is holds


def test_the_torque_cost_claim_needs_location_and_both_ratios():
    def claim(k, dx, t2):
        return V.all_of(V.near(k, 100.0, KS), V.ratio_within(dx, 1.16, 0.1),
                        V.ratio_within(t2, 1.09, 0.1))[0]
    assert claim(100.0, 1.16, 1.09) is True
    assert claim(100.0, 0.966, 1.44) is False      # the case once wrongly called "agrees"
    assert claim(80.0, 1.16, 1.09) is False
    assert claim(100.0, 1.16, 1.2) is False


def test_interior_maximum():
    assert V.interior_maximum([0, 1, 2], [1.0, 2.0, 1.9])[0] is True
    assert V.interior_maximum([0, 1, 2], [2.0, 1.0, 0.5])[0] is False    # at the start
    assert V.interior_maximum([0, 1, 2], [0.5, 1.0, 1.01])[0] is False   # at the end


def test_differs_and_unresolved_on_a_coarse_grid():
    assert V.differs(80.0, 90.0, KS, paper_shift=5.0)[0] is True
    assert V.differs(80.0, 80.0, KS, paper_shift=5.0)[0] is None      # 5 < step 10
    assert V.differs(80.0, 80.0, KS, paper_shift=15.0)[0] is False
    row = V.verdict("shift", "80 and 80", V.differs(80.0, 80.0, KS, paper_shift=5.0))
    assert row.verdict == "not resolved on this grid"


def test_verdicts_are_computed_and_quick_runs_issue_none():
    assert V.verdict("c", "o", (True, "t")).verdict == V.AGREES
    assert V.verdict("c", "o", (False, "t")).verdict == V.DISAGREES
    assert V.verdict("c", "o", (True, "t"), quick=True).verdict == V.QUICK
    assert V.verdict("c", "o", (False, "t"), quick=True).verdict == V.QUICK


def test_table_rows_escape_pipes():
    t = V.table([V.verdict("|x| small", "|x| = 1", V.holds(True, "|x| < 2"))])
    lines = t.splitlines()
    assert lines[0] == "| paper | ours | criterion | verdict |"
    assert lines[2].count(" | ") == 3 and "\\|x\\|" in lines[2]
