"""Benchmark: a 16-point atlas on a 2-worker Dask LocalCluster against the same atlas serially.

    python benchmarks/bench_atlas.py [--workers 2] [--free design.k_minus] [--multistart 0]

Grid: body drag 0…22 N × depth scale 0.5…2 (4 × 4), reference problem, N = 400, the given free
fields (default: the uniform k−). Each run is the command a user types, in a fresh process and
a fresh output folder — ``codesign atlas … --scheduler serial`` and ``… --scheduler local:N`` —
with the compiled model already in the disk cache (a first run compiles once; that is not what
is compared). So both pay what a user pays: the serial run builds the CasADi functions once, the
cluster starts its workers and each builds them once. Prints both wall times, the speedup, and
the largest difference between the two tables' Δx (they must agree to round-off).
"""
from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GRID = ["body.drag_N=0:22:4", "medium.depth_scale=0.5:2:4"]


def run(scheduler: str, out: Path, free, multistart: int) -> float:
    argv = [sys.executable, "-m", "codesign", "atlas", "problems/reference.yaml", "--no-plot",
            "--multistart", str(multistart), "--scheduler", scheduler, "--out", str(out)]
    argv += sum((["--free", f] for f in free), []) + sum((["--grid", g] for g in GRID), [])
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, cwd=ROOT, capture_output=True)
    return time.perf_counter() - t0


def table(out: Path) -> list:
    with open(out / "atlas.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--free", action="append", default=None)
    ap.add_argument("--multistart", type=int, default=0)
    args = ap.parse_args()
    free = args.free or ["design.k_minus"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run([sys.executable, "-m", "codesign", "simulate", "problems/reference.yaml",
                        "--no-plot", "--out", str(tmp / "warm")], check=True, cwd=ROOT,
                       capture_output=True)                       # the disk cache is warm
        t_serial = run("serial", tmp / "serial", free, args.multistart)
        t_dask = run(f"local:{args.workers}", tmp / "dask", free, args.multistart)
        a, b = table(tmp / "serial"), table(tmp / "dask")
    dx = max(abs(float(r["cycle_displacement_cm"]) - float(s["cycle_displacement_cm"]))
             for r, s in zip(a, b))
    ok = sum(r["verified"] == "True" for r in a)
    print(f"16-point atlas, free {', '.join(free)}, multistart {args.multistart} at the seed, "
          f"N = 400; {ok}/16 points verified; whole commands, fresh processes")
    print(f"{'run':<34}{'wall [s]':>10}")
    print(f"{'codesign atlas --scheduler serial':<34}{t_serial:>10.1f}")
    print(f"{f'codesign atlas --scheduler local:{args.workers}':<34}{t_dask:>10.1f}")
    print(f"speedup {t_serial / t_dask:.2f}x (goal >= 1.7x on 2 cores); largest Δx difference "
          f"between the tables {dx:.2e} cm")


if __name__ == "__main__":
    main()
