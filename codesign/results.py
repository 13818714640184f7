"""Persisting results: JSON + CSV + PNG beside a copy of the problem, written atomically.

Everything a command writes is first rendered in memory; :func:`write_bundle` then writes each
file to a temporary name in the target folder and renames it into place, so a reader never sees a
half-written file and a run that fails before writing leaves nothing behind. No pickle.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import tempfile
from pathlib import Path

import numpy as np
import yaml


def versions() -> dict:
    import casadi
    import matplotlib
    import scipy

    from . import __version__
    return {"codesign": __version__, "casadi": casadi.__version__, "numpy": np.__version__,
            "scipy": scipy.__version__, "matplotlib": matplotlib.__version__,
            "python": platform.python_version()}


def _clean(o):
    """JSON-safe: numpy scalars/arrays to Python, non-finite floats to None."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, (np.floating, float)):
        f = float(o)
        return f if math.isfinite(f) else None
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def to_json(obj) -> str:
    return json.dumps(_clean(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def to_csv(header: list[str], rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow(["" if (isinstance(v, float) and not math.isfinite(v)) else
                    (f"{v:.10g}" if isinstance(v, float) else v) for v in row])
    return buf.getvalue()


def problem_yaml(problem) -> str:
    return yaml.safe_dump(problem.to_dict(), sort_keys=False)


def figure_png(fig) -> bytes:
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def write_bundle(out_dir: str | Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write ``{name: content}`` into ``out_dir``, each file atomically. Returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, content in files.items():
        data = content.encode() if isinstance(content, str) else content
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", dir=out)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.replace(tmp, out / name)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(out / name)
    return written


def trajectory_csv(traj) -> str:
    """t, x, φ1, q per joint, actuator torque per sample of a Trajectory (units in the header)."""
    m = traj.q.shape[1]
    header = ["t_s", "x_cm", "phi1_rad"] + [f"q{i + 2}_rad" for i in range(m)] + ["torque_Ncm"]
    rows = ([float(traj.t[k]), float(traj.x[k]), float(traj.phi1[k]), *map(float, traj.q[k]),
             float(traj.torque[k])] for k in range(len(traj.t)))
    return to_csv(header, rows)
