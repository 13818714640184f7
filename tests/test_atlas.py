"""The design atlas: the same table on every executor, and a killed atlas resumed with every
point exactly once."""
import csv
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import codesign as cd
from codesign.atlas import atlas, parse_axis, tree
from codesign.executor import SerialExecutor, executor_from, local_executor

from .conftest import PROBLEMS, ROOT

REF = PROBLEMS / "reference.yaml"
GRID = ["body.drag_N=0:10:2", "medium.depth_scale=0.5:1.5:2"]


def _same_rows(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        for x, y in zip(ra, rb):
            if isinstance(x, float):
                assert (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, rel=1e-9,
                                                                               abs=1e-12)
            else:
                assert x == y


def test_grid_axes_and_the_warm_start_tree():
    assert parse_axis("body.drag_N=0:22:12").values[-1] == 22.0
    assert len(parse_axis("body.drag_N=0:22:12").values) == 12
    assert parse_axis("medium.depth_scale=0.5,1,2").values == (0.5, 1, 2)
    seed, parent = tree((3, 4))
    assert seed == (1, 2) and parent[seed] is None and len(parent) == 12
    for idx, par in parent.items():              # every parent is a grid neighbour ...
        if par is not None:
            assert sum(abs(i - j) for i, j in zip(idx, par)) == 1
    depth = {}
    for idx in parent:                           # ... one step closer to the seed
        d, cur = 0, idx
        while parent[cur] is not None:
            cur, d = parent[cur], d + 1
        depth[idx] = d
        assert d == sum(abs(i - s) for i, s in zip(idx, seed))


@pytest.fixture(scope="module")
def serial_atlas():
    problem = cd.load_problem(REF)
    opts = cd.SolveOptions(free=("design.k_minus",), multistart=0)
    return problem, opts, atlas(problem, opts, GRID, executor=SerialExecutor())


def test_atlas_is_the_same_serially_on_processes_and_on_a_dask_cluster(serial_atlas):
    problem, opts, a = serial_atlas
    header, rows = a.table()
    assert len(rows) == 4 and all(r[header.index("verified")] for r in rows)
    # the optimum at each point is at least each fixed design's (they are starts of its solve)
    inside = 0
    for r in a.rows.values():
        assert not r["fixed"]["paper optimal"]["in_design_space"]      # tapered, not uniform
        for f in r["fixed"].values():
            if f["in_design_space"] and f["converged"]:
                inside += 1
                assert r["cycle_displacement_cm"] >= f["cycle_displacement_cm"] - 1e-4
    assert inside == 4                     # uniform k− = 100 is in the space at every point
    with local_executor(None, 2) as ex:
        _same_rows(atlas(problem, opts, GRID, executor=ex).table()[1], rows)
    with executor_from("local:2") as ex:
        _same_rows(atlas(problem, opts, GRID, executor=ex).table()[1], rows)


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def test_a_killed_atlas_resumes_with_every_point_exactly_once(tmp_path, serial_atlas):
    out = tmp_path / "atlas"
    argv = [sys.executable, "-m", "codesign", "atlas", str(REF), "--free", "design.k_minus",
            "--multistart", "0", "--no-plot", "--out", str(out), "--scheduler", "serial"] + \
        sum((["--grid", g] for g in GRID), [])
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(argv, stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            env=env)
    points = out / "points"
    t0 = time.time()
    while not (points.is_dir() and any(p / "point.json" for p in points.iterdir()
                                       if (p / "point.json").exists())):
        assert proc.poll() is None, "the atlas ended before it could be killed"
        assert time.time() - t0 < 120
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    first = sorted(p.name for p in points.iterdir() if (p / "point.json").exists())
    assert 1 <= len(first) < 4, "kill after the first points"
    rerun = subprocess.run(argv + ["--json"], capture_output=True, text=True, env=env,
                           timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    import json
    summary = json.loads(rerun.stdout)
    assert summary["computed_this_run"] == 4 - len(first)      # nothing finished recomputed
    stored = sorted(p.name for p in points.iterdir() if not p.name.startswith("."))
    assert stored == ["p000_000", "p000_001", "p001_000", "p001_001"]
    table = _csv(out / "atlas.csv")
    idx = [tuple(r[:2]) for r in table[1:]]
    assert len(idx) == 4 and len(set(idx)) == 4                  # every point exactly once
    header, rows = serial_atlas[2].table()                      # and nothing lost or changed
    dx = header.index("cycle_displacement_cm")
    assert [float(r[dx]) for r in table[1:]] == pytest.approx([r[dx] for r in rows], rel=1e-9)


def test_no_gain_is_stated_over_a_fixed_design_whose_cycle_did_not_converge(serial_atlas):
    import copy
    a = copy.deepcopy(serial_atlas[2])
    idx = sorted(a.rows)[0]
    a.rows[idx]["fixed"]["paper suboptimal"]["converged"] = False
    header, rows = a.table()
    gain = header.index("gain over paper suboptimal cm")
    assert math.isnan(rows[0][gain]) and not math.isnan(rows[1][gain])
    assert rows[0][header.index("paper suboptimal converged")] is False
    Z = a.grid("cycle_displacement_cm", fixed="paper suboptimal")
    assert math.isnan(Z[idx]) and np.isfinite(Z).sum() == Z.size - 1
    from codesign.atlas import atlas_markdown
    assert "did not converge at 1 points" in atlas_markdown(a)
