"""Persisting results: JSON + CSV + PNG beside a copy of the problem, written atomically, and
read back by :func:`load_result`.

Everything a result writes is first rendered in memory; :func:`write_bundle` then writes the
whole folder beside its target and swaps it into place in one step, so a reader never sees a
half-written or mixed folder and a run that fails before writing leaves nothing behind. No
pickle.

Bundles (one folder each; ``problem.yaml`` holds the problem and, for solves and fronts, the
solver settings as its ``codesign:`` section, so the folder reproduces the run):

- simulate: ``summary.json`` (:meth:`SimulationResult.summary`), ``trajectory.csv`` (t, x, φ1,
  q per joint, torque, velocities; full precision), ``simulate.png``;
- solve: ``solution.json`` (:meth:`CycleSolution.summary`), ``solution.npz`` (the
  :class:`~codesign.nlp.WarmStart` arrays), ``cycle.csv`` (the cycle, as trajectory.csv),
  ``solve.png``;
- pareto: ``pareto.json`` (:meth:`ParetoFront.summary`), ``pareto.csv``, ``pareto.png``.
"""
from __future__ import annotations

import contextlib
import csv
import datetime
import functools
import io
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from .validate import load_yaml


@functools.lru_cache(maxsize=1)
def _git_commit() -> str | None:
    """The commit of the checkout codesign runs from (None outside a git checkout)."""
    root = Path(__file__).resolve().parents[1]
    if not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def provenance() -> dict:
    """Who computed a result: versions, git commit, command line, UTC time."""
    return {**versions(), "git_commit": _git_commit(), "command": list(sys.argv),
            "utc_time": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}


@functools.lru_cache(maxsize=1)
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


def figure_png(fig) -> bytes:
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


MARKER = ".codesign-bundle"   # marks a folder as one run's result, which a new run may replace


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        f = libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    return f(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0


def _check_target(out: Path, flag: str = "--out", probe: bool = True) -> None:
    """Refuse, before anything is computed, a result folder that cannot be one: a file, a
    path under a file, a place where no folder can be made (read-only, /proc, /sys; skipped
    with ``probe=False`` where a folder was just made there), or a folder of someone else's
    files. Nothing is left behind by the check."""
    from .validate import ProblemError
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ProblemError(f"{flag} {out}: exists and is not a folder; choose a folder path")
    if probe:
        check_writable(out, flag)
    if out.is_dir() and any(out.iterdir()) and not (out / MARKER).exists() and not (
            out / "problem.yaml").exists():       # problem.yaml: a bundle of the first version
        raise ProblemError(f"{flag} {out}: holds files that are not a codesign result; choose an "
                           f"empty or new folder (a result folder is replaced whole)")


def check_writable(out: Path, flag: str = "--out") -> None:
    """Refuse a folder path under which no folder can be made (nothing is left behind)."""
    from .validate import ProblemError
    out = Path(out)
    base = out.parent
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise ProblemError(f"{flag} {out}: {base} is not a folder; choose a folder path")
    try:                                          # can a sibling folder be made here?
        os.rmdir(tempfile.mkdtemp(prefix=".codesign-probe.", dir=base))
    except OSError as exc:
        raise ProblemError(f"{flag} {out}: cannot write under {base} ({exc.strerror}); choose a "
                           f"writable folder") from None


def run_id(command: str, problem, options=None, settings: dict | None = None) -> str:
    """A short name for one run's inputs: 8 hex digits of a hash of the command, the problem,
    the solver options and the command's own settings (a rerun of the same inputs gets the same
    folder; runs that differ in any input get their own)."""
    import hashlib
    blob = json.dumps({"command": command, "problem": problem.to_dict(),
                       "options": options.to_dict() if options is not None else None,
                       "settings": settings or {}}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:8]


LATEST = "latest"


def point_latest(base: str | Path, name: str) -> Path:
    """Make ``base/latest`` point at ``base/name`` in one step (a relative symbolic link,
    renamed over the old one)."""
    base = Path(base)
    tmp = base / f".{LATEST}.{os.getpid()}.tmp"
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()
    os.symlink(name, tmp)
    os.replace(tmp, base / LATEST)
    return base / LATEST


def write_bundle(out_dir: str | Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write ``{name: content}`` as the whole of folder ``out_dir``: every file goes into a
    temporary sibling folder, which is then swapped into place in one step (an atomic exchange
    on Linux, two renames elsewhere) — a reader, an interrupted run or a concurrent one sees
    either the old bundle or the new, never a mix, and no file of the old run survives beside the
    new. Concurrent writers to one folder are serialised by a lock. Files get the user's umask
    permissions. A folder with other files than a result's is refused (ProblemError)."""
    import fcntl
    import shutil
    out = Path(out_dir)
    _check_target(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    mask = _umask()
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new.{os.getpid()}.", dir=out.parent))
    try:
        for name, content in {**files, MARKER: "one codesign run's result\n"}.items():
            data = content.encode() if isinstance(content, str) else content
            (tmp / name).write_bytes(data)
            os.chmod(tmp / name, 0o666 & ~mask)
        os.chmod(tmp, 0o777 & ~mask)
        lock = os.open(out.parent, os.O_RDONLY)     # the parent folder itself is the lock
        try:
            fcntl.flock(lock, fcntl.LOCK_EX)
            _remove_stale(out)
            _check_target(out, probe=False)     # again under the lock: tmp proves writability
            if not out.exists():
                os.rename(tmp, out)
            elif _exchange(tmp, out):
                shutil.rmtree(tmp)          # tmp now holds the old bundle
            else:
                old = out.with_name(f".{out.name}.old.{os.getpid()}")
                os.rename(out, old)
                os.rename(tmp, out)
                shutil.rmtree(old)
        finally:
            os.close(lock)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return [out / name for name in files]


def _remove_stale(out: Path) -> None:
    """Remove the temporary folders of earlier writes to ``out`` whose process is gone (killed
    mid-write: they hold a half-written new bundle or the old one after its exchange)."""
    import shutil
    for p in out.parent.glob(f".{out.name}.new.*"):
        try:
            pid = int(p.name[len(out.name) + 6:].split(".", 1)[0])
        except ValueError:
            continue
        if pid != os.getpid() and not _alive(pid):
            shutil.rmtree(p, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def write_files(out_dir: str | Path, files: dict[str, str | bytes]) -> list[Path]:
    """Add or replace single files in a folder (each atomically; the rest of it untouched)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mask = _umask()
    written = []
    for name, content in files.items():
        data = content.encode() if isinstance(content, str) else content
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", dir=out)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.chmod(tmp, 0o666 & ~mask)
            os.replace(tmp, out / name)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(out / name)
    return written


def trajectory_csv(traj) -> str:
    """t, x, φ1, q per joint, actuator torque, then the velocities ẋ, q̇ per sample of a
    Trajectory (units in the header; full precision; row 0's torque and velocities are empty)."""
    m = traj.q.shape[1]
    header = (["t_s", "x_cm", "phi1_rad"] + [f"q{i + 2}_rad" for i in range(m)] +
              ["torque_Ncm", "xdot_cm_s"] + [f"q{i + 2}dot_rad_s" for i in range(m)])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    data = np.column_stack([traj.t, traj.x, traj.phi1, traj.q, traj.torque, traj.v])
    for row in data:
        w.writerow(["" if not math.isfinite(v) else repr(float(v)) for v in row])
    return buf.getvalue()


def read_trajectory_csv(path: Path):
    """A :class:`~codesign.simulate.Trajectory` from :func:`trajectory_csv`'s file."""
    from .simulate import Trajectory
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    a = np.array([[float(v) if v != "" else np.nan for v in r] for r in body], float)
    m = sum(1 for h in header if h.startswith("q") and h.endswith("_rad"))
    return Trajectory(t=a[:, 0], x=a[:, 1], q=a[:, 3:3 + m], phi1=a[:, 2], torque=a[:, 3 + m],
                      v=a[:, 4 + m:5 + 2 * m])


# ---------------------------------------------------------------------------------------------
# bundles
def bundle_yaml(problem, options=None) -> str:
    """problem.yaml of a bundle: the problem, and the solver settings as ``codesign:``."""
    d = problem.to_dict()
    if options is not None:
        d["codesign"] = options.to_dict()
    return yaml.safe_dump(d, sort_keys=False, allow_unicode=True)


def save_simulation(res, out_dir, plot: bool = True, animate: bool = False) -> Path:
    files = {"problem.yaml": bundle_yaml(res.problem), "summary.json": to_json(res.summary()),
             "trajectory.csv": trajectory_csv(res.trajectory)}
    if plot:
        from . import plots
        files["simulate.png"] = figure_png(plots.simulation_figure(res, title=res.problem.name))
    if animate and res.success:
        from . import plots
        files["simulate.gif"] = plots.animation_gif(
            res.trajectory, res.problem, res.steps_per_cycle, cycles=min(2, res.cycles),
            frames=40, title=f"{res.problem.name}: the last {min(2, res.cycles)} of {res.cycles} cycles")
    write_bundle(out_dir, files)
    return Path(out_dir)


def save_solution(sol, out_dir, plot: bool = True, animate: bool = False) -> Path:
    files = {"problem.yaml": bundle_yaml(sol.problem, sol.options),
             "solution.json": to_json(sol.summary())}
    if sol.warm_start is not None:
        files["cycle.csv"] = trajectory_csv(sol.trajectory)
        files["solution.npz"] = sol.warm_start.to_npz()
        if plot:
            from . import plots
            files["solve.png"] = figure_png(plots.solution_figure(sol, title=sol.problem.name))
        if animate:
            from . import plots
            files["solve.gif"] = plots.animation_gif(
                sol.trajectory, sol.problem, sol.steps_per_cycle, cycles=1,
                title=f"{sol.problem.name}: the co-designed periodic cycle ({sol.status})")
    write_bundle(out_dir, files)
    return Path(out_dir)


def save_front(front, out_dir, plot: bool = True) -> Path:
    from .pareto import front_rows
    header, rows = front_rows(front)
    files = {"problem.yaml": bundle_yaml(front.problem, front.options),
             "pareto.json": to_json(front.summary()), "pareto.csv": to_csv(header, rows)}
    if plot:
        from .fronts import pareto_figure
        files["pareto.png"] = figure_png(pareto_figure(front))
    write_bundle(out_dir, files)
    return Path(out_dir)


def _read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def _bundle_problem(d: Path):
    from .nlp.options import SolveOptions
    from .problem import problem_from_dict
    raw = load_yaml((d / "problem.yaml").read_text())
    options = SolveOptions.from_dict(raw["codesign"]) if raw.get("codesign") else None
    return problem_from_dict(raw), options


def _nan(v):
    return math.nan if v is None else v


def load_result(path):
    """Read a bundle written by ``simulate``, ``solve`` or ``pareto`` (CLI or ``.save``) back into
    its result object, whose ``.summary()`` equals the JSON file written."""
    from .validate import ProblemError
    d = Path(path)
    loaders = {"summary.json": _load_simulation, "solution.json": _load_solution,
               "pareto.json": _load_front}
    if not any((d / n).is_file() for n in loaders) and (d / LATEST).is_dir():
        d = d / LATEST                         # a command's folder: its latest run
    for name, loader in loaders.items():
        if (d / name).is_file():
            return loader(d, _read_json(d / name))
    raise ProblemError(f"{d}: not a codesign result folder (no {', '.join(loaders)})")


def _load_simulation(d: Path, s: dict):
    from .simulate import SimulationResult
    problem, _ = _bundle_problem(d)
    traj = read_trajectory_csv(d / "trajectory.csv")
    return SimulationResult(
        s["success"], s["status"], s["message"], s["cycles"], s["steps_per_cycle"],
        _nan(s["net_displacement_cm"]), tuple(s["cycle_displacement_cm"]),
        _nan(s["third_cycle_displacement_cm"]), _nan(s["torque_cost_N2cm2"]),
        tuple(s["recovered_step_indices"]), s["unrecovered_steps"], s["max_residual"],
        s["wall_time_s"], traj, s.get("step_halving"), s["failed_step"], problem,
        s.get("provenance", {}))


def _load_solution(d: Path, s: dict):
    from .nlp.result import CycleSolution, Verification, WarmStart
    problem, options = _bundle_problem(d)
    has_cycle = (d / "solution.npz").is_file()
    return CycleSolution(
        s["success"], s["status"], s["message"], s["verified"], s["design"], s["design_full"],
        _nan(s["cycle_displacement_cm"]), _nan(s["torque_cost_N2cm2"]), s["objective"],
        Verification.from_summary(s["verification"]), s["iterations"], s["wall_time_s"],
        s["steps_per_cycle"], s["history"], tuple(s["starts"]), tuple(s.get("optima", ())),
        screening=tuple(s.get("screening", ())), trajectory=read_trajectory_csv(d / "cycle.csv") if has_cycle else None,
        warm_start=WarmStart.load(d) if has_cycle else None, problem=problem, options=options,
        provenance=s.get("provenance", {}))


def _load_front(d: Path, s: dict):
    from .pareto import ParetoFront, ParetoPoint
    problem, options = _bundle_problem(d)
    points = tuple(ParetoPoint(**{k: (_nan(v) if k in ("cycle_displacement_cm",
                                                       "torque_cost_N2cm2") else v)
                                  for k, v in p.items()}) for p in s["points"])
    return ParetoFront(s["problem"], tuple(s["free"]), points, s["wall_time_s"], s["iterations"],
                       problem=problem, options=options, provenance=s.get("provenance", {}),
                       references=tuple(s.get("references", ())))
