"""What a run needs of the machine, estimated before it starts, so that a run that cannot fit is
refused with the estimate (exit 2) instead of taking the machine down or dying of MemoryError.

The figures are measured, not derived: a 5-link simulation written to ``trajectory.csv`` peaks at
about 700 bytes per time sample (13 columns; 374 MB for 400 000 samples, 123 MB for 40 000, the
rest being the interpreter, CasADi and NumPy), i.e. about 54 bytes per column and sample: the
arrays themselves (8 bytes each, twice: the march and the trajectory) and the full-precision CSV
text (about 20 characters, held as text and then as bytes). :data:`BYTES_PER_VALUE` rounds this up.
"""
from __future__ import annotations

import os

from .validate import ProblemError

BYTES_PER_VALUE = 64          # per column and time sample, trajectory + its CSV (measured: ~54)
ARRAY_BYTES_PER_VALUE = 24    # per column and time sample, the arrays alone
BASE_BYTES = 200 * 2**20      # the interpreter with CasADi, NumPy and the compiled model
MAX_SWEEP_VALUES = 10_000     # a sweep's points; beyond this a grid belongs in a study or atlas


def available_bytes() -> int:
    """Memory the kernel says a new allocation can get (MemAvailable), else the physical
    memory, else a very large number (no check) on systems that say neither."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 2**62


def simulation_bytes(samples: int, columns: int, *, written: bool = True,
                     halving: bool = False) -> int:
    """Peak memory of one simulation of ``samples`` time samples with ``columns`` values each
    (t, x, φ1, q, torque, velocities); ``written``: its trajectory CSV is made too;
    ``halving``: a second run at twice the samples follows (its arrays only)."""
    per = BYTES_PER_VALUE if written else ARRAY_BYTES_PER_VALUE
    need = samples * columns * per
    if halving:
        need += 2 * samples * columns * ARRAY_BYTES_PER_VALUE
    return BASE_BYTES + need


def require(need: int, fields: str, what: str) -> None:
    """Raise a one-line :class:`ProblemError` naming ``fields`` when ``need`` bytes exceed what
    is available (with a 20 % margin for everything else on the machine)."""
    have = available_bytes()
    if need > 0.8 * have:
        raise ProblemError(f"{fields}: {what} needs about {_gib(need)} of memory and "
                           f"{_gib(have)} is available here; accepted: runs that fit "
                           f"(fewer steps or cycles)")


def check_simulation(problem, *, steps_per_cycle: int | None = None, cycles: int | None = None,
                     written: bool = True, halving: bool = False) -> None:
    """Refuse a simulation of ``problem`` (its own grid unless given) that will not fit."""
    N = steps_per_cycle or problem.simulation.steps_per_cycle
    C = cycles or problem.simulation.cycles
    samples = N * C + 1
    columns = 2 * problem.mechanism.links + 3     # t, x, φ1, q, torque, ẋ, q̇
    require(simulation_bytes(samples, columns, written=written, halving=halving),
            "simulation.steps_per_cycle × simulation.cycles",
            f"{N} × {C} = {samples - 1:.3g} steps")


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"
