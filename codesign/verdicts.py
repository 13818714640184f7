"""Verdicts on the paper's claims, each by a stated, computed criterion.

A study states a claim of the paper, our figure, and a *criterion* — a test on numbers written
beside the verdict, e.g. "location within one grid step (±10 N·cm/rad)", "ratio within 10 %",
"same sign". The verdict is computed from the criterion, never worded by hand:

``agrees``
    the criterion holds;
``disagrees``
    it does not;
``not resolved on this grid``
    the claim is about a location finer than the grid can tell (the paper's value and ours are
    both inside one grid step of each other's neighbours, but the claim needs more);
``not judged (--quick)``
    a ``--quick`` run uses coarse grids and reduced solves; it reports its figures but issues no
    verdict, so that it never states one that the full run contradicts.

Each criterion is a small function returning ``(holds, text)``; :func:`verdict` turns a
criterion's outcome into the row of a summary table.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

AGREES, DISAGREES = "agrees", "disagrees"
QUICK = "not judged (--quick)"


@dataclass(frozen=True)
class Verdict:
    claim: str            # the paper's claim, in its words or close to them
    ours: str             # our figure(s)
    criterion: str        # the test applied, with its numbers
    verdict: str          # AGREES, DISAGREES, QUICK or "not resolved on this grid"

    def row(self) -> str:
        cells = (c.replace("|", "\\|") for c in (self.claim, self.ours, self.criterion,
                                                  self.verdict))
        return "| " + " | ".join(cells) + " |"


def verdict(claim: str, ours: str, criterion: tuple[bool | None, str], quick: bool = False
            ) -> Verdict:
    """A table row from a criterion's ``(holds, text)``; ``holds`` None: not resolvable."""
    holds, text = criterion
    if quick:
        v = QUICK
    elif holds is None:
        v = "not resolved on this grid"
    else:
        v = AGREES if holds else DISAGREES
    return Verdict(claim, ours, text, v)


def table(rows) -> str:
    """The markdown table of a study's verdicts."""
    return "\n".join(["| paper | ours | criterion | verdict |", "|---|---|---|---|"] +
                     [r.row() for r in rows]) + "\n"


def grid_step(grid, at: float) -> float:
    """The grid's spacing next to ``at`` (the larger of the two neighbouring gaps)."""
    g = np.sort(np.asarray(grid, float))
    i = int(np.argmin(np.abs(g - at)))
    gaps = [g[i] - g[i - 1]] if i > 0 else []
    gaps += [g[i + 1] - g[i]] if i < len(g) - 1 else []
    return float(max(gaps)) if gaps else 0.0


def near(ours: float, paper: float, grid, unit: str = "") -> tuple[bool, str]:
    """Our location within one grid step of the paper's."""
    step = grid_step(grid, ours)
    u = _unit(unit)
    return (abs(ours - paper) <= step + 1e-12,
            f"location within one grid step of {paper:g}{u} (step {step:g}{u})")


def ratio_within(ours: float, target: float, rel: float, what: str = "value",
                 source: str = "the paper's ") -> tuple[bool, str]:
    """|ours/target − 1| ≤ rel."""
    ok = bool(np.isfinite(ours) and abs(ours / target - 1.0) <= rel + 1e-12)
    return ok, f"{what} within {100 * rel:g} % of {source}{target:g}"


def _unit(unit: str) -> str:
    return unit if unit in ("", "°") else f" {unit}"


def all_of(*criteria: tuple[bool | None, str]) -> tuple[bool | None, str]:
    """Every criterion holds (None if any is unresolved and none fails)."""
    oks = [c[0] for c in criteria]
    text = "; ".join(c[1] for c in criteria)
    if any(o is False for o in oks):
        return False, text
    if any(o is None for o in oks):
        return None, text
    return True, text


def interior_maximum(xs, ys, what: str = "the swept range") -> tuple[bool, str]:
    """The maximum of ys lies strictly inside the range of xs (not at either end)."""
    y = np.asarray(ys, float)
    i = int(np.nanargmax(y))
    return 0 < i < len(y) - 1, f"maximum strictly inside {what}"


def differs(a: float, b: float, grid, unit: str = "", paper_shift: float | None = None
            ) -> tuple[bool | None, str]:
    """Two optimum locations differ. When they coincide and the paper's shift is smaller than
    the grid step there, this grid cannot tell: None (not resolved)."""
    step = grid_step(grid, a)
    u = _unit(unit)
    if a != b:
        return True, f"the two locations differ (grid step {step:g}{u})"
    if paper_shift is not None and paper_shift < step:
        return None, (f"the two locations differ; the paper's shift {paper_shift:g}{u} is below "
                      f"this grid's step {step:g}{u}")
    return False, f"the two locations differ (grid step {step:g}{u})"


def holds(ok: bool, text: str) -> tuple[bool, str]:
    """A criterion computed by the caller, with its text."""
    return bool(ok), text
