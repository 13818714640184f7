"""Every bad input a user has been seen to give, as one table: each must exit 2 with one line on
stderr naming the field (or flag) and what is accepted, no traceback, and leave every file and
folder as it was (nothing written, nothing changed, no default results/ folder made)."""
import hashlib
import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from codesign.cli import main

from .conftest import PROBLEMS

REF = PROBLEMS / "reference.yaml"
SOLVE1 = ["solve", str(REF), "--multistart", "0", "--no-plot"]


def _problem_text(**edits):
    text = REF.read_text()
    for old, new in edits.items():
        assert old in text
        text = text.replace(old, new)
    return text


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """Bad files: a binary one, UTF-16, malformed YAML, a duplicated key, an escaping name,
    a plain file, and warm starts that are truncated, of another grid, of another mechanism."""
    d = tmp_path_factory.mktemp("inputs")
    (d / "binary.yaml").write_bytes(b"\x00\x01\x02\xff\xfe" * 10)
    (d / "utf16.yaml").write_text(REF.read_text(), encoding="utf-16")
    (d / "malformed.yaml").write_text("name: [oops\nmechanism: {links: 5\n")
    (d / "twice.yaml").write_text(_problem_text(**{"name: reference": "name: a\nname: b"}))
    (d / "escape.yaml").write_text(_problem_text(**{"name: reference": "name: ../../x"}))
    (d / "a_file").write_text("not a folder")
    for tag, over in (("N200", ["--set", "codesign.steps_per_cycle=200"]),
                      ("links3", ["--set", "mechanism.links=3", "--set",
                                  "design.k_minus=100", "--set", "design.k_plus=700"])):
        assert main(SOLVE1 + over + ["--out", str(d / tag)]) in (0, 3)
    good = (d / "N200" / "solution.npz").read_bytes()
    (d / "truncated.npz").write_bytes(good[: len(good) // 2])
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("w.npy", b"garbage")
    (d / "garbage.npz").write_bytes(buf.getvalue())
    np.savez(d / "nan.npz", **{k: v for k, v in np.load(d / "N200" / "solution.npz").items()
                               if k != "w"}, w=np.full(np.load(d / "N200" / "solution.npz")
                                                       ["w"].shape, np.nan))
    return d


CASES = [
    # (id, argv with {d} for the inputs folder, what the one line must say)
    ("binary-file", ["simulate", "{d}/binary.yaml"], "must be a UTF-8 text file"),
    ("utf16-file", ["simulate", "{d}/utf16.yaml"], "must be a UTF-8 text file"),
    ("malformed-yaml", ["simulate", "{d}/malformed.yaml"], "malformed YAML"),
    ("duplicate-key", ["simulate", "{d}/twice.yaml"], "name"),
    ("name-escapes", ["simulate", "{d}/escape.yaml"], "name: must be letters, digits"),
    ("missing-file", ["simulate", "{d}/nosuch.yaml"], "cannot read problem file"),
    ("folder-as-file", ["simulate", "{d}"], "cannot read problem file"),
    ("out-is-a-file", ["simulate", REF, "--out", "{d}/a_file"], "--out {d}/a_file: exists and is not a folder"),
    ("out-in-proc", ["simulate", REF, "--out", "/proc/x"], "--out /proc/x: cannot write under"),
    ("out-under-dev-null", ["simulate", REF, "--out", "/dev/null/x"], "/dev/null is not a folder"),
    ("unknown-key", ["simulate", REF, "--set", "design.typo=1"], "design.typo: unknown key"),
    ("negative-stiffness", ["simulate", REF, "--set", "design.k_minus=-5"],
     "design.k_minus: must be a finite number >= 0"),
    ("wrong-list-length", ["simulate", REF, "--set", "design.k_minus=[1,2]"],
     "design.k_minus: must be a number or a list of 4 values"),
    ("zero-period", ["simulate", REF, "--set", "stroke.period_s=0"], "stroke.period_s: must be"),
    ("non-physical-length", ["simulate", REF, "--set", "mechanism.link_length_cm=-2"],
     "mechanism.link_length_cm: must be"),
    ("one-link", ["simulate", REF, "--set", "mechanism.links=1"], "mechanism.links: must be an integer in [2, 50]"),
    ("odd-steps", ["simulate", REF, "--set", "simulation.steps_per_cycle=401"],
     "simulation.steps_per_cycle: must be an even integer"),
    ("unknown-law", ["simulate", REF, "--set", "medium.law=honey"], "medium.law: must be one of"),
    ("not-a-number", ["simulate", REF, "--set", "design.k_minus=abc"], "design.k_minus: must be"),
    ("set-bad-yaml", ["simulate", REF, "--set", "design.k_minus=[1,"], "design.k_minus: value '[1,' is not valid YAML"),
    ("set-without-equals", ["simulate", REF, "--set", "design.k_minus"], "dotted.key=VALUE"),
    ("too-much-memory", ["simulate", REF, "--set", "simulation.steps_per_cycle=10000000",
                         "--set", "simulation.cycles=100000"],
     "simulation.steps_per_cycle × simulation.cycles: 10000000 × 100000"),
    ("sweep-too-many", ["sweep", REF, "--param", "design.k_minus", "--values", "0:1e9:1"],
     "--values: at most 10000 values"),
    ("sweep-bad-values", ["sweep", REF, "--param", "design.k_minus", "--values", "a:b"], "--values: must be"),
    ("sweep-bad-value", ["sweep", REF, "--param", "design.k_minus", "--values", "10,-1"], "design.k_minus"),
    ("sweep-unknown-param", ["sweep", REF, "--param", "design.nosuch", "--values", "1"], "design.nosuch"),
    ("sweep-workers-0", ["sweep", REF, "--param", "design.k_minus", "--values", "10", "--workers", "0"],
     "--workers: must be an integer >= 1, got 0"),
    ("nothing-free", ["solve", REF, "--set", "codesign.free=[]"], "codesign.free: nothing to choose"),
    ("unknown-free", ["solve", REF, "--free", "design.nosuch"], "codesign.free[0]: must be one of"),
    ("free-power-fraction-of-a-spline", ["solve", REF, "--free", "stroke.power_fraction", "--set",
                                         "stroke.shape=spline", "--set",
                                         "stroke.knots_deg=[0,90,180,90]"],
     "--free stroke.power_fraction: needs stroke.shape: triangle"),
    ("free-power-fraction-no-room", ["solve", REF, "--free", "stroke.power_fraction", "--set",
                                     "stroke.max_rate_deg_s=312"],
     "stroke.max_rate_deg_s: 312 deg/s leaves no power fraction"),
    ("free-knots-of-a-triangle", ["solve", REF, "--free", "stroke.knots_deg"],
     "--free stroke.knots_deg: needs stroke.shape: spline"),
    ("stroke-outside-range", ["simulate", REF, "--set", "stroke.amplitude_deg=200"],
     "stroke.range_deg: the triangle's extremes 0 and amplitude_deg reach 0…200 deg"),
    ("stroke-too-fast", ["simulate", REF, "--set", "stroke.power_fraction=0.1"],
     "stroke.max_rate_deg_s: the stroke turns at up to"),
    ("unknown-objective", ["solve", REF, "--objective", "fastest"], "codesign.objective: must be one of"),
    ("negative-budget", ["solve", REF, "--budget", "-5"], "codesign.torque_budget_N2cm2: must be"),
    ("nan-budget", ["solve", REF, "--budget", "nan"], "codesign.torque_budget_N2cm2: must be"),
    ("negative-multistart", ["solve", REF, "--multistart", "-1"], "codesign.multistart: must be"),
    ("odd-screen-grid", ["solve", REF, "--set", "codesign.screen_steps_per_cycle=101"],
     "codesign.screen_steps_per_cycle: must be an even integer in [4, 100000], got 101"),
    ("screen-keep-0", ["solve", REF, "--set", "codesign.screen_keep=0"],
     "codesign.screen_keep: must be an integer in [1, 1000], got 0"),
    ("unknown-ipopt-option", SOLVE1 + ["--set", "codesign.ipopt={nosuch_option: 1}"],
     "codesign.ipopt: No such IPOPT option: nosuch_option"),
    ("ipopt-option-type", SOLVE1 + ["--set", "codesign.ipopt={tol: abc}"], "codesign.ipopt:"),
    ("warm-start-missing", SOLVE1 + ["--warm-start", "{d}/nosuch.npz"], "--warm-start"),
    ("warm-start-truncated", SOLVE1 + ["--warm-start", "{d}/truncated.npz"], "--warm-start"),
    ("warm-start-garbage", SOLVE1 + ["--warm-start", "{d}/garbage.npz"], "--warm-start"),
    ("warm-start-nan", SOLVE1 + ["--warm-start", "{d}/nan.npz", "--set", "codesign.steps_per_cycle=200"],
     "warm start: the solution holds non-finite values"),
    ("warm-start-other-grid", SOLVE1 + ["--warm-start", "{d}/N200"], "on 200 steps/cycle; this solve has"),
    ("warm-start-other-mechanism", SOLVE1 + ["--warm-start", "{d}/links3"],
     "warm start: the solution's cycle has 2403 values and 1 design values; this solve needs 4005"),
    ("pareto-points-1", ["pareto", REF, "--points", "1"], "--points: must be an integer in [2, 200], got 1"),
    ("fronts-points-1", ["fronts", REF, "--points", "1"], "--points: must be an integer in [2, 200], got 1"),
    ("baseline-seed", ["baseline", REF, "--free", "design.k_minus", "--seed", "-1"],
     "--seed: must be an integer >= 0, got -1"),
    ("baseline-population", ["baseline", REF, "--free", "design.k_minus", "--population", "0"],
     "--population: must be an integer >= 4, got 0"),
    ("baseline-workers", ["baseline", REF, "--free", "design.k_minus", "--workers", "-3"],
     "--workers: must be an integer >= 1, got -3"),
    ("baseline-generations", ["baseline", REF, "--free", "design.k_minus", "--generations", "0"],
     "--generations: must be an integer >= 1"),
    ("export-to-a-file", ["inspect", REF, "--export", "{d}/a_file"], "--export {d}/a_file: exists and is not a folder"),
    ("export-in-proc", ["inspect", REF, "--export", "/proc/x"], "--export /proc/x: cannot write under"),
    ("unknown-study", ["study", "nosuch"], "study: must be one of"),
]


def _tree(root: Path) -> dict:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            if p.is_file() else "dir" for p in sorted(root.rglob("*"))}


@pytest.mark.parametrize("argv,match", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2_and_changes_nothing(inputs, tmp_path, monkeypatch, capsys,
                                                          argv, match):
    monkeypatch.chdir(tmp_path)                  # the default results/ would appear here
    argv = [str(a).replace("{d}", str(inputs)) for a in argv]
    match = match.replace("{d}", str(inputs))
    before = _tree(inputs)
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if not ln.startswith(("[solve]", "[pareto]"))]
    assert len(lines) == 1 and lines[0].startswith("codesign: error: "), err
    assert match in lines[0]
    assert _tree(inputs) == before                # nothing changed among the inputs ...
    assert list(tmp_path.iterdir()) == []         # ... and nothing written in the working folder
