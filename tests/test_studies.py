"""Each study's --quick variant runs and its result has the expected shape."""
import json

import numpy as np
import pytest

from codesign.cli import main
from codesign.fabrication import calibration_fit, four_point_bending_stiffness, thickness_table

from .conftest import PROBLEMS

REF = str(PROBLEMS / "reference.yaml")


def _run(name, tmp_path, capsys):
    out = tmp_path / name
    assert main(["study", name, REF, "--quick", "--json", "--out", str(out)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert (out / "summary.md").read_text().startswith("## ")
    assert any(p.suffix == ".png" for p in out.iterdir())
    assert any(p.suffix == ".csv" for p in out.iterdir())
    return s


def test_stiffness_sweep_shape(tmp_path, capsys):
    s = _run("stiffness-sweep", tmp_path, capsys)
    assert s["checks"]["asymmetric_interior_maximum"]
    assert s["checks"]["symmetric_steady_zero"]


def test_torque_cost_shape(tmp_path, capsys):
    s = _run("torque-cost", tmp_path, capsys)
    assert s["checks"]["torque_rises_with_restriction"]


def test_body_drag_and_media_run(tmp_path, capsys):
    assert _run("body-drag", tmp_path, capsys)["checks"]["curves_finite"]
    assert _run("media", tmp_path, capsys)["checks"]["curves_finite"]


def test_drag_depth_says_whether_both_signs(tmp_path, capsys):
    s = _run("drag-depth", tmp_path, capsys)
    md = (tmp_path / "drag-depth" / "summary.md").read_text()
    assert ("both signs" in md) == s["checks"]["both_signs"]
    assert ("one sign only" in md) == (not s["checks"]["both_signs"])


def test_joint_wise_quick(tmp_path, capsys):
    s = _run("joint-wise", tmp_path, capsys)
    assert s["checks"]["ipopt_success"]


def test_fabrication_study_and_functions(tmp_path, capsys):
    _run("fabrication", tmp_path, capsys)
    fit = calibration_fit()
    assert fit.slope > 0 and 0.9 < fit.r2 <= 1
    np.testing.assert_allclose(fit.thickness(fit.stiffness([1.5, 3.0, 4.7])), [1.5, 3.0, 4.7])
    rows = thickness_table({"k_plus": [700] * 4, "k_minus": [700, 47, 28, 12]}, fit)
    assert rows[0]["note"] != "ok" and rows[1]["note"] == "ok"


def test_four_point_bending_closed_form():
    # d → ∞: the joint is straight (θ = 2 arctan(a/d) → 0), k = F a / (2π)
    assert four_point_bending_stiffness(2.0, 3.0, 1e12) == pytest.approx(2 * 3 / (2 * np.pi))
    # d = a: θ = π/2, k = F a / (2 (π − π/2)) = F a / π
    assert four_point_bending_stiffness(2.0, 3.0, 3.0) == pytest.approx(2 * 3 / np.pi)
    with pytest.raises(ValueError, match="a and d must be > 0 cm"):
        four_point_bending_stiffness(1.0, 0.0, 1.0)
