"""The command line: JSON output, files written, bad input leaves nothing behind."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from codesign.cli import main

from .conftest import PROBLEMS, ROOT

REF = str(PROBLEMS / "reference.yaml")


def test_simulate_json_and_files(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["simulate", REF, "--set", "design.k_minus=100", "--json", "--out", str(out)])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    for key in ("net_displacement_cm", "cycle_displacement_cm", "torque_cost_N2cm2",
                "unrecovered_steps", "success", "message", "wall_time_s"):
        assert key in s
    assert s["success"] is True and s["unrecovered_steps"] == 0
    assert len(s["cycle_displacement_cm"]) == 10 and s["net_displacement_cm"] > 0
    assert sorted(p.name for p in out.iterdir()) == [".codesign-bundle", "problem.yaml",
                                                      "simulate.png", "summary.json",
                                                      "trajectory.csv"]
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert lines[0].startswith("t_s,x_cm,phi1_rad,q2_rad") and len(lines) == 4002


def test_malformed_yaml_from_the_shell(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [oops\n")
    proc = subprocess.run([sys.executable, "-m", "codesign", "simulate", str(bad), "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert "malformed YAML" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_sweep_writes_table_and_figure(tmp_path, capsys):
    out = tmp_path / "sw"
    rc = main(["sweep", REF, "--param", "design.k_minus", "--values", "10,100,300",
               "--set", "simulation.cycles=3", "--json", "--out", str(out)])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert [p["value"] for p in s["points"]] == [10, 100, 300]
    assert all(p["success"] for p in s["points"])
    assert (out / "sweep.png").stat().st_size > 1000
    assert len((out / "sweep.csv").read_text().splitlines()) == 4


# every other bad input: tests/test_bad_input.py (one table)


def test_summaries_record_provenance(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["simulate", REF, "--set", "simulation.cycles=1", "--no-plot", "--json",
                 "--out", str(out)]) == 0
    prov = json.loads(capsys.readouterr().out)["provenance"]
    assert {"codesign", "casadi", "numpy", "git_commit", "command", "utc_time"} <= set(prov)
    assert prov["utc_time"].endswith("+00:00")


def test_halving_change_above_tolerance_is_a_warning(tmp_path, capsys):
    rc = main(["simulate", REF, "--set", "simulation.steps_per_cycle=4", "--set",
               "simulation.cycles=2", "--halving", "--no-plot", "--json", "--out",
               str(tmp_path / "h")])
    captured = capsys.readouterr()
    s = json.loads(captured.out)
    if s["success"] and s["step_halving"]["success"]:
        assert "warning" in s["step_halving"] and "too coarse" in captured.err
    assert rc in (0, 3)
    rc = main(["simulate", REF, "--set", "simulation.cycles=2", "--halving", "--no-plot",
               "--json", "--out", str(tmp_path / "ok")])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and "warning" not in s["step_halving"]


def test_a_bundle_is_replaced_whole_and_an_interrupted_write_leaves_the_old(tmp_path, capsys,
                                                                             monkeypatch):
    from codesign import results
    out = tmp_path / "b"
    assert main(["simulate", REF, "--set", "simulation.cycles=1", "--out", str(out)]) == 0
    assert (out / "simulate.png").exists()
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    # the next run to the same folder writes no figure: the old figure must not survive
    assert main(["simulate", REF, "--set", "simulation.cycles=2", "--no-plot", "--out",
                 str(out)]) == 0
    assert not (out / "simulate.png").exists()
    assert (out / "summary.json").read_bytes() != old["summary.json"]
    kept = {p.name: p.read_bytes() for p in out.iterdir()}
    calls = {"n": 0}
    real = Path.write_bytes

    def dies_midway(self, data):              # a kill after the first file of the new bundle
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(self, data)
    monkeypatch.setattr(Path, "write_bytes", dies_midway)
    with pytest.raises(KeyboardInterrupt):
        results.write_bundle(out, {"a.txt": "1", "b.txt": "2"})
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == kept      # old bundle intact
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".b.new")] == []
    mode = (out / "summary.json").stat().st_mode & 0o777
    assert mode == 0o666 & ~_umask()                                    # the user's umask


def _umask():
    import os
    m = os.umask(0)
    os.umask(m)
    return m


def test_out_on_a_foreign_folder_or_a_file_is_refused(tmp_path, capsys):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    rc = main(["simulate", REF, "--set", "simulation.cycles=1", "--out", str(foreign)])
    assert rc == 2 and "not a codesign result" in capsys.readouterr().err
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    rc = main(["simulate", REF, "--set", "simulation.cycles=1", "--out", str(a_file)])
    assert rc == 2 and "is not a folder" in capsys.readouterr().err
    assert a_file.read_text() == "x"


def test_animate_writes_a_gif_of_the_limb(tmp_path, capsys):
    from PIL import Image
    out = tmp_path / "a"
    assert main(["simulate", REF, "--set", "simulation.cycles=2", "--set",
                 "simulation.steps_per_cycle=40", "--no-plot", "--animate", "--out",
                 str(out)]) == 0
    with Image.open(out / "simulate.gif") as im:
        assert im.n_frames == 80 and im.size[0] > 300
