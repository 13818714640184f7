"""Ctrl-C stops a run within seconds and leaves the earlier result as it was; workers die with
their parent."""
import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import PROBLEMS, ROOT

REF = str(PROBLEMS / "reference.yaml")
EIGHT = ["--set", "design.k_minus=[100,100,100,100]", "--set", "design.k_plus=[700,700,700,700]",
         "--free", "design.k_minus", "--free", "design.k_plus"]


def _digest(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def _cmd(*args):
    return [sys.executable, "-m", "codesign", *args]


def test_sigint_stops_a_solve_and_keeps_the_earlier_bundle(tmp_path):
    out = tmp_path / "solve"
    done = subprocess.run(_cmd("solve", REF, "--multistart", "0", "--set",
                               "codesign.steps_per_cycle=200", "--out", str(out)),
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr[-1000:]
    before = _digest(out)
    proc = subprocess.Popen(_cmd("solve", REF, *EIGHT, "--multistart", "4", "--out", str(out)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    time.sleep(6)                         # well inside the solve (it takes tens of seconds)
    assert proc.poll() is None, "the solve ended before it could be interrupted"
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    rc = proc.wait(timeout=30)
    waited = time.perf_counter() - t0
    err = proc.stderr.read()
    assert rc == 130 and waited < 5.0, (rc, waited, err[-1000:])
    assert "interrupted" in err and "Traceback" not in err
    assert _digest(out) == before          # the earlier result is untouched


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_workers_die_with_a_killed_parent(tmp_path):
    out = tmp_path / "sweep-unique-name"
    proc = subprocess.Popen(_cmd("sweep", REF, "--param", "design.k_minus", "--values",
                                 "1:700:0.5", "--no-plot", "--out", str(out)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)

    def workers():
        found = []
        for pid in os.listdir("/proc"):
            if not pid.isdigit() or int(pid) == proc.pid:
                continue
            try:
                cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if str(out) in cmdline:
                found.append(int(pid))
        return found
    deadline = time.time() + 60
    while not workers() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.5)
    assert workers(), "the sweep started no worker processes"
    proc.kill()
    proc.wait()
    deadline = time.time() + 10
    while workers() and time.time() < deadline:
        time.sleep(0.2)
    assert workers() == []
