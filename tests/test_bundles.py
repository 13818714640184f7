"""Result folders under kills and reruns: a kill -9 during a write leaves the earlier bundle
whole; runs of different inputs get their own folders with ``latest`` at the newest."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

from codesign.cli import main

from .conftest import PROBLEMS, ROOT

REF = str(PROBLEMS / "reference.yaml")

# writes bundles of 6 files of 2 MB each, every file stamped with the bundle's number, forever
WRITER = textwrap.dedent("""
    import sys
    from codesign.results import write_bundle
    out, i = sys.argv[1], 0
    while True:
        i += 1
        stamp = f"{i:08d}".encode()
        write_bundle(out, {f"f{j}.bin": stamp * 250_000 for j in range(6)})
        print(i, flush=True)
""")


def _stamps(folder):
    """The bundle numbers found in the folder's files (one number: a whole bundle)."""
    return {p.read_bytes()[:8] for p in folder.iterdir() if p.name.endswith(".bin")}


def test_kill_9_during_writes_leaves_one_whole_bundle(tmp_path):
    out = tmp_path / "bundle"
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for attempt in range(6):
        proc = subprocess.Popen([sys.executable, str(script), str(out)], stdout=subprocess.PIPE,
                                text=True, env=env)
        first = proc.stdout.readline()              # at least one bundle is in place ...
        assert first.strip(), "the writer wrote nothing"
        time.sleep(0.05 + 0.037 * attempt)          # ... and the kill lands mid-way somewhere
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        files = sorted(p.name for p in out.iterdir())
        assert files == [".codesign-bundle"] + [f"f{j}.bin" for j in range(6)]
        assert len(_stamps(out)) == 1, f"attempt {attempt}: a mixed folder {_stamps(out)}"
        assert all(p.stat().st_size == 2_000_000 for p in out.glob("*.bin"))
    # the killed writers' temporary folders are removed by the next write, which is whole too
    from codesign.results import write_bundle
    write_bundle(out, {"f0.bin": b"x"})
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".bundle.new")] == []
    assert sorted(p.name for p in out.iterdir()) == [".codesign-bundle", "f0.bin"]


def test_runs_of_different_inputs_get_their_own_folders_and_latest(tmp_path, monkeypatch,
                                                                   capsys):
    monkeypatch.chdir(tmp_path)
    base = tmp_path / "results" / "reference" / "simulate"
    assert main(["simulate", REF, "--set", "simulation.cycles=1", "--no-plot"]) == 0
    assert main(["simulate", REF, "--set", "simulation.cycles=2", "--no-plot"]) == 0
    runs = sorted(p for p in base.iterdir() if not p.name.startswith(".") and p.name != "latest")
    assert len(runs) == 2                                   # nothing overwritten
    cycles = {json.loads((p / "summary.json").read_text())["cycles"] for p in runs}
    assert cycles == {1, 2}
    latest = base / "latest"
    assert latest.is_symlink() and json.loads((latest / "summary.json").read_text())["cycles"] == 2
    # the same inputs again: the same folder, and latest moves to it
    assert main(["simulate", REF, "--set", "simulation.cycles=1", "--no-plot"]) == 0
    assert len([p for p in base.iterdir() if not p.name.startswith(".")]) == 3
    assert json.loads((latest / "summary.json").read_text())["cycles"] == 1
    import codesign as cd
    assert cd.load_result(base).cycles == 1                 # a command's folder: its latest
    capsys.readouterr()
