"""Problem files: YAML → frozen, validated dataclasses.

This is the only place where untyped data enters the tool. Every field is checked on load; an
error names the field by its dotted path, the accepted range and the value received, e.g.

    design.k_minus[2]: must be a finite number >= 0 N·cm/rad, got -3.0

Units throughout: cm, s, N, rad (stiffness N·cm/rad, torque N·cm, damping N·cm·s/rad).

Schema (every key is required unless marked optional; unknown keys are errors)::

    name: str
    mechanism: {links: int >= 2, link_length_cm: > 0, plate_height_cm: > 0}
    stroke:    {period_s: > 0, amplitude_deg: (0, 360], optional: shape: triangle | spline,
                power_fraction: [0.05, 0.95], knots_deg: list of 4..64 [deg] (spline),
                range_deg: [lo, hi], max_rate_deg_s: > 0, max_torque_Ncm: > 0}
    design:    {spring: asymmetric | symmetric | hard_stop,
                k_plus, k_minus: number or list per passive joint [N·cm/rad], >= 0,
                theta_low_deg: number or list per passive joint [deg], in [-180, 0],
                damping: number or list per passive joint [N·cm·s/rad], >= 0,
                smoothing_rad: > 0 (δ of the smoothed spring), k_stop: > 0 [N·cm/rad]}
    body:      {drag_N: >= 0, drag_smoothing_cm_s: > 0}
    medium:    {law: a registered law (granular | viscous), depth_scale: > 0,
                <law>: that law's coefficients (codesign.model.media), e.g.
                granular: {C_S: >= 0 [N/cm³], C_F: >= 0 [N/cm³], gamma0: (0, π/2) [rad],
                           z_mid_cm: > 0, eps_cm_s: > 0},
                viscous:  {C_par: >= 0 [N·s/cm²], C_perp: >= 0 [N·s/cm²]}}
    simulation: {cycles: int >= 1, steps_per_cycle: even int >= 4, newton_tol: > 0,
                 max_newton_iter: int >= 1, max_subdivisions: int >= 0}
    codesign:  optional solver settings; not part of the Problem: they load into a
               :class:`codesign.nlp.SolveOptions` (``load_options``), validated here too.

A :class:`Problem` is physics only (mechanism, stroke, design, body, medium, simulation); how it
is optimised is a separate, frozen :class:`codesign.nlp.SolveOptions`.
"""
from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

import yaml

from .model.media import LAWS
from .model.springs import SPRINGS
from .validate import (Number, ProblemError, build, choice, fmt, integer, load_yaml, lookup,
                       number, per_joint)

__all__ = ["Problem", "ProblemError", "load_problem", "problem_from_dict", "read_problem_file",
           "split_overrides", "parse_override", "unit_of"]


# ---------------------------------------------------------------------------------------------
# sections
@dataclass(frozen=True)
class Mechanism:
    """links: number of rigid links (joint 1 actuated, joints 2..links passive);
    link_length_cm: L [cm]; plate_height_cm: vertical extent h of each link [cm];
    fold_limit_deg: |q| at which a link meets its neighbour [deg] (180: it lies on it), a stiff
    contact of fold_stiffness [N·cm/rad] beyond it, with a quadratic onset over
    fold_smoothing_rad [rad] (exactly zero inside the limit; see codesign.model.springs).
    actuation: ``proximal`` (joint 1 driven, the others passive springs) or ``all`` (every joint
    driven, each distal joint along its own periodic spline of ``joint_knots`` knots, chosen by
    :mod:`codesign.actuated`; no springs)."""
    links: int
    link_length_cm: float
    plate_height_cm: float
    fold_limit_deg: float = 180.0
    fold_stiffness: float = 5000.0
    fold_smoothing_rad: float = 0.01
    actuation: str = "proximal"
    joint_knots: int = 12

    def __post_init__(self):
        integer("mechanism.links", self.links, lo=2, hi=50)
        number("mechanism.link_length_cm", self.link_length_cm, lo=0, lo_open=True, unit="cm")
        number("mechanism.plate_height_cm", self.plate_height_cm, lo=0, lo_open=True, unit="cm")
        number("mechanism.fold_limit_deg", self.fold_limit_deg, lo=0, hi=180, lo_open=True,
               unit="deg")
        number("mechanism.fold_stiffness", self.fold_stiffness, lo=0, lo_open=True,
               unit="N·cm/rad")
        number("mechanism.fold_smoothing_rad", self.fold_smoothing_rad, lo=0, hi=0.2,
               lo_open=True, unit="rad")
        choice("mechanism.actuation", self.actuation, ("proximal", "all"))
        integer("mechanism.joint_knots", self.joint_knots, lo=4, hi=64)

    @property
    def passive_joints(self) -> int:
        return self.links - 1


RANGE_TOL_DEG = 1e-4    # a stroke optimised against its range sits there to IPOPT's tolerance
RATE_TOL = 1e-6         # (relative) likewise for the rate limit


@dataclass(frozen=True)
class Stroke:
    """The actuated joint's stroke: link 1's absolute angle over one period [s]
    (:mod:`codesign.model.stroke`).

    shape : ``triangle`` (0 → amplitude_deg → 0, the power stroke taking ``power_fraction`` of
        the period) or ``spline`` (the periodic cubic spline through ``knots_deg``, K ≥ 4 values
        at equally spaced phases j/K).
    range_deg : [lo, hi] the angles the body allows [deg]; max_rate_deg_s : the motor's speed
        limit [deg/s] (default twice the paper's triangle speed, 2 × 2·180°/T); max_torque_Ncm :
        optional torque limit [N·cm]. The range and the rate hold at every grid point of the
        cycle (checked on the simulation grid when the problem is built).
    """
    period_s: float
    amplitude_deg: float = 180.0
    shape: str = "triangle"
    power_fraction: float = 0.5
    knots_deg: tuple | None = None
    range_deg: tuple = (0.0, 180.0)
    max_rate_deg_s: float | None = None
    max_torque_Ncm: float | None = None

    def __post_init__(self):
        number("stroke.period_s", self.period_s, lo=0, lo_open=True, unit="s")
        number("stroke.amplitude_deg", self.amplitude_deg, lo=0, hi=360, lo_open=True, unit="deg")
        choice("stroke.shape", self.shape, ("triangle", "spline"))
        number("stroke.power_fraction", self.power_fraction, lo=0.05, hi=0.95)
        r = self.range_deg
        if not isinstance(r, (list, tuple)) or len(r) != 2:
            raise ProblemError(f"stroke.range_deg: must be [lo, hi] in degrees, got {fmt(r)}")
        lo = number("stroke.range_deg[0]", r[0], lo=-360, hi=360, unit="deg")
        hi = number("stroke.range_deg[1]", r[1], lo=lo, hi=360, lo_open=True, unit="deg")
        object.__setattr__(self, "range_deg", (float(lo), float(hi)))
        if self.max_rate_deg_s is not None:
            number("stroke.max_rate_deg_s", self.max_rate_deg_s, lo=0, lo_open=True,
                   unit="deg/s")
        if self.max_torque_Ncm is not None:
            number("stroke.max_torque_Ncm", self.max_torque_Ncm, lo=0, lo_open=True,
                   unit="N·cm")
        if self.shape == "spline":
            k = self.knots_deg
            if not isinstance(k, (list, tuple)) or not 4 <= len(k) <= 64:
                raise ProblemError(f"stroke.knots_deg: a spline needs a list of 4 to 64 angles "
                                   f"[deg], got {fmt(k)}")
            object.__setattr__(self, "knots_deg", tuple(
                number(f"stroke.knots_deg[{i}]", v, lo=lo, hi=hi, unit="deg")
                for i, v in enumerate(k)))
        elif self.knots_deg is not None:
            raise ProblemError("stroke.knots_deg: only for stroke.shape spline (the triangle "
                               "is set by amplitude_deg and power_fraction)")

    @property
    def rate_limit_deg_s(self) -> float:
        """The speed limit in force: max_rate_deg_s, or twice the paper's triangle speed."""
        return self.max_rate_deg_s if self.max_rate_deg_s is not None else \
            2 * (2 * 180.0 / self.period_s)

    def check_limits(self, steps: int) -> None:
        """Range and rate at every point of a grid of ``steps`` per cycle (the triangle's
        extremes and speeds are exact; a spline's are checked where it is evaluated: the
        simulation's grid, as the co-design NLP holds them on its own)."""
        from .model.stroke import stroke_at_phase
        lo, hi = self.range_deg
        if self.shape == "triangle":
            A, f = self.amplitude_deg, self.power_fraction
            ext, rate = (0.0, A), A / (min(f, 1 - f) * self.period_s)
            where = "the triangle's extremes 0 and amplitude_deg"
        else:
            phi = np.rad2deg(stroke_at_phase(self, np.arange(steps + 1) / steps))
            ext = (float(phi.min()), float(phi.max()))
            rate = float(np.max(np.abs(np.diff(phi)))) * steps / self.period_s
            where = "the spline between its knots"
        if ext[0] < lo - RANGE_TOL_DEG or ext[1] > hi + RANGE_TOL_DEG:
            raise ProblemError(f"stroke.range_deg: {where} reach {ext[0]:.4g}…{ext[1]:.4g} deg, "
                               f"outside the range [{lo:g}, {hi:g}] deg")
        if rate > self.rate_limit_deg_s * (1 + RATE_TOL):
            raise ProblemError(f"stroke.max_rate_deg_s: the stroke turns at up to {rate:.4g} "
                               f"deg/s, above the limit {self.rate_limit_deg_s:.4g} deg/s")


@dataclass(frozen=True)
class Design:
    """Passive-joint design. Per-joint fields are a number (uniform) or a tuple, proximal → distal.

    k_plus, k_minus : stiffness resisting power-stroke bending (q > 0) / recovery folding (q < 0)
        [N·cm/rad]; for ``symmetric`` springs k_minus must equal k_plus.
    theta_low_deg : lower joint stop of the ``hard_stop`` joint [deg], in [-180, 0].
    damping : viscous joint damping c [N·cm·s/rad].
    smoothing_rad : δ of sp(a) = ½(a + √(a²+δ²) − δ) [rad].
    k_stop : stiffness of the hard stop [N·cm/rad].
    """
    spring: str
    k_plus: Number
    k_minus: Number
    theta_low_deg: Number
    damping: Number
    smoothing_rad: float = 0.01
    k_stop: float = 5000.0

    def __post_init__(self):
        lookup(SPRINGS, "design.spring", self.spring)
        for name in ("k_plus", "k_minus"):
            object.__setattr__(self, name, per_joint(f"design.{name}", getattr(self, name),
                                                       lo=0, unit="N·cm/rad"))
        object.__setattr__(self, "theta_low_deg", per_joint(
            "design.theta_low_deg", self.theta_low_deg, lo=-180, hi=0, unit="deg"))
        object.__setattr__(self, "damping", per_joint("design.damping", self.damping, lo=0,
                                                        unit="N·cm·s/rad"))
        number("design.smoothing_rad", self.smoothing_rad, lo=0, hi=1, lo_open=True, unit="rad")
        number("design.k_stop", self.k_stop, lo=0, lo_open=True, unit="N·cm/rad")


@dataclass(frozen=True)
class Body:
    """Coulomb body drag F_body = −F_b ẋ/√(ẋ² + ε_b²): drag_N = F_b [N], drag_smoothing_cm_s = ε_b."""
    drag_N: float
    drag_smoothing_cm_s: float = 1.0

    def __post_init__(self):
        number("body.drag_N", self.drag_N, lo=0, hi=1e4, unit="N")
        number("body.drag_smoothing_cm_s", self.drag_smoothing_cm_s, lo=0, lo_open=True,
                unit="cm/s")


@dataclass(frozen=True)
class Medium:
    """law: the registered force law that acts (:data:`codesign.model.media.LAWS`);
    depth_scale: s = z_target / z_reference multiplies every medium force (for the viscous law a
    plain force scale); sections: the coefficients given per law name (the active one required).
    ``medium.granular`` etc. read a section; ``coefficients`` is the active law's."""
    law: str
    depth_scale: float
    sections: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        lookup(LAWS, "medium.law", self.law)
        number("medium.depth_scale", self.depth_scale, lo=0, hi=100, lo_open=True)
        if self.sections.get(self.law) is None:
            raise ProblemError(f"medium.{self.law}: required when medium.law is {self.law!r}, "
                               f"got nothing")

    @property
    def coefficients(self):
        return self.sections[self.law]

    def __getattr__(self, name):             # medium.granular, medium.viscous, ...
        if name in LAWS:
            return self.__dict__.get("sections", {}).get(name)
        raise AttributeError(name)

    def to_dict(self) -> dict:
        return {"law": self.law, "depth_scale": self.depth_scale,
                **{k: dataclasses.asdict(v) for k, v in self.sections.items()}}


@dataclass(frozen=True)
class Simulation:
    """Implicit-Euler settings: cycles simulated, steps per stroke cycle (even, so that the stroke
    reversal lies on the grid), Newton tolerance on the scaled residual, iteration cap, and how many
    times a failing step may be halved."""
    cycles: int
    steps_per_cycle: int
    newton_tol: float = 1e-9
    max_newton_iter: int = 50
    max_subdivisions: int = 8

    def __post_init__(self):
        integer("simulation.cycles", self.cycles, lo=1, hi=100000)
        integer("simulation.steps_per_cycle", self.steps_per_cycle, lo=4, hi=10**7, even=True)
        number("simulation.newton_tol", self.newton_tol, lo=0, hi=1e-3, lo_open=True)
        integer("simulation.max_newton_iter", self.max_newton_iter, lo=1, hi=10000)
        integer("simulation.max_subdivisions", self.max_subdivisions, lo=0, hi=30)


@dataclass(frozen=True)
class Problem:
    name: str
    mechanism: Mechanism
    stroke: Stroke
    design: Design
    body: Body
    medium: Medium
    simulation: Simulation

    def __post_init__(self):
        if not isinstance(self.name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*",
                                                              self.name):
            raise ProblemError(f"name: must be letters, digits, '_', '-' or '.', starting with a "
                               f"letter or digit (it names the output folder), got "
                               f"{fmt(self.name)}")
        m = self.mechanism.passive_joints
        d = self.design
        for fname in ("k_plus", "k_minus", "theta_low_deg", "damping"):
            v = getattr(d, fname)
            if isinstance(v, tuple) and len(v) != m:
                raise ProblemError(f"design.{fname}: must be a number or a list of {m} values "
                                   f"(one per passive joint), got a list of {len(v)}")
        for tied, leader in SPRINGS[d.spring].tied.items():
            a, b = tied.split(".")[1], leader.split(".")[1]
            if self.joint_values(a) != self.joint_values(b):
                raise ProblemError(f"{tied}: must equal {leader} for a {d.spring} spring, "
                                   f"got {b}={getattr(d, b)!r}, {a}={getattr(d, a)!r}")

    def joint_values(self, name: str) -> tuple[float, ...]:
        """A per-joint design field expanded to one value per passive joint."""
        v = getattr(self.design, name)
        m = self.mechanism.passive_joints
        return tuple(float(x) for x in v) if isinstance(v, tuple) else (float(v),) * m

    def to_dict(self) -> dict:
        def conv(o):
            if isinstance(o, tuple):
                return [conv(x) for x in o]
            if isinstance(o, Mapping):
                return {k: conv(v) for k, v in o.items()}
            return o
        out = {f.name: (getattr(self, f.name) if f.name == "name"
                        else getattr(self, f.name).to_dict() if f.name == "medium"
                        else dataclasses.asdict(getattr(self, f.name)))
               for f in dataclasses.fields(self)}
        return conv(out)

    def replace(self, **changes) -> "Problem":
        """A copy with dotted-path overrides, re-validated: ``p.replace(**{"body.drag_N": 2})``.
        Solver settings (``codesign.*``) are not part of a Problem: use ``SolveOptions.replace``."""
        raw = self.to_dict()
        for key, value in changes.items():
            if key == "codesign" or key.startswith("codesign."):
                raise ProblemError(f"{key}: solver settings are not part of a Problem; set them "
                                   f"on a SolveOptions (options.replace(...))")
            _set_dotted(raw, key, value)
        return problem_from_dict(raw)


# ---------------------------------------------------------------------------------------------
# loading
_SECTIONS = {"mechanism": Mechanism, "stroke": Stroke, "design": Design, "body": Body,
             "simulation": Simulation}
SOLVER_SECTION = "codesign"


def _build_medium(raw: Any) -> Medium:
    if not isinstance(raw, Mapping):
        raise ProblemError(f"medium: must be a mapping of fields, got {fmt(raw)}")
    raw = dict(raw)
    accepted = ["law", "depth_scale", *LAWS]
    unknown = sorted(set(raw) - set(accepted))
    if unknown:
        raise ProblemError(f"medium.{unknown[0]}: unknown key (accepted: {', '.join(accepted)})")
    for key in ("law", "depth_scale"):
        if key not in raw:
            raise ProblemError(f"medium.{key}: required field is missing")
    sections = {k: build(LAWS[k].coefficients, raw[k], f"medium.{k}") for k in LAWS
                if raw.get(k) is not None}
    return Medium(raw["law"], raw["depth_scale"], sections)


def problem_from_dict(raw: Any) -> Problem:
    """Validate a parsed problem mapping into a :class:`Problem` (raises :class:`ProblemError`).
    A ``codesign`` section (solver settings) is accepted and left to ``SolveOptions``."""
    if not isinstance(raw, Mapping):
        raise ProblemError(f"(top level): must be a mapping of sections, got {fmt(raw)}")
    top = {f.name for f in dataclasses.fields(Problem)} | {SOLVER_SECTION}
    unknown = sorted(set(raw) - top)
    if unknown:
        raise ProblemError(f"{unknown[0]}: unknown key (accepted: {', '.join(sorted(top))})")
    for key in sorted(top - {SOLVER_SECTION}):
        if key not in raw:
            raise ProblemError(f"{key}: required field is missing")
    kwargs = {k: build(cls, raw[k], k) for k, cls in _SECTIONS.items()}
    kwargs["medium"] = _build_medium(raw["medium"])
    problem = Problem(name=raw["name"], **kwargs)
    # the stroke's limits at every point of the simulation grid (a problem a user builds; the
    # tool's own grid changes of a built problem, e.g. the step-halving check, are not re-checked)
    problem.stroke.check_limits(min(problem.simulation.steps_per_cycle, 100_000))
    return problem


def _set_dotted(raw: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    node = raw
    for i, part in enumerate(parts[:-1]):
        if not isinstance(node, dict):
            raise ProblemError(f"{'.'.join(parts[:i])}: is not a section, cannot set {key}")
        node = node.setdefault(part, {})
    if not isinstance(node, dict):
        raise ProblemError(f"{'.'.join(parts[:-1])}: is not a section, cannot set {key}")
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """``"design.k_minus=[700,47,28,12]"`` → ``("design.k_minus", [700, 47, 28, 12])``."""
    if "=" not in text:
        raise ProblemError(f"--set {text}: must have the form dotted.key=VALUE")
    key, value = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ProblemError(f"--set {text}: the key before '=' is empty")
    try:
        parsed = load_yaml(value)
    except yaml.YAMLError as exc:
        raise ProblemError(f"{key}: value {value!r} is not valid YAML "
                           f"({yaml_error_line(exc)})") from None
    return key, parsed


def split_overrides(overrides) -> tuple[list[str], list[str]]:
    """``--set`` items for the problem and for the solver settings (``codesign.*``)."""
    overrides = list(overrides or ())
    solver = [o for o in overrides if o.split("=", 1)[0].strip().startswith(SOLVER_SECTION + ".")
              or o.split("=", 1)[0].strip() == SOLVER_SECTION]
    return [o for o in overrides if o not in solver], solver


def yaml_error_line(exc) -> str:
    """A YAML error in one line: where (line, column) and what."""
    mark = getattr(exc, "problem_mark", None)
    what = " ".join(str(x) for x in (getattr(exc, "context", None),
                                     getattr(exc, "problem", None)) if x) or str(exc)
    what = " ".join(what.split())
    return f"line {mark.line + 1}, column {mark.column + 1}: {what}" if mark else what


MAX_PROBLEM_BYTES = 1_000_000   # a problem file is a page of YAML, never a data file


def read_problem_file(path: str | Path, overrides=()) -> dict:
    """The parsed mapping of a problem file with ``dotted.key=VALUE`` overrides applied."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ProblemError(f"{path}: cannot read problem file ({exc.strerror})") from None
    if len(data) > MAX_PROBLEM_BYTES:
        raise ProblemError(f"{path}: a problem file must be at most {MAX_PROBLEM_BYTES} bytes, "
                           f"got {len(data)}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemError(f"{path}: must be a UTF-8 text file (byte {exc.start} is not UTF-8; "
                           f"save it as UTF-8)") from None
    if "\x00" in text:
        raise ProblemError(f"{path}: must be a UTF-8 text file, got binary data (NUL bytes)")
    try:
        raw = load_yaml(text)
    except yaml.YAMLError as exc:
        raise ProblemError(f"{path}: malformed YAML ({yaml_error_line(exc)})") from None
    if raw is None:
        raise ProblemError(f"{path}: empty problem file")
    if not isinstance(raw, dict):
        raise ProblemError(f"(top level): must be a mapping of sections, got {fmt(raw)}")
    for item in overrides or ():
        key, value = parse_override(item)
        _set_dotted(raw, key, value)
    return raw


def load_problem(path: str | Path, overrides=None) -> Problem:
    """Read a problem YAML file, apply ``dotted.key=VALUE`` overrides, validate.

    The file's ``codesign:`` section (solver settings) is validated too, but is not part of the
    returned Problem: ``codesign.nlp.load_options(path, overrides)`` reads it."""
    raw = read_problem_file(path, overrides)
    problem = problem_from_dict(raw)
    from .nlp.options import SolveOptions     # lazy: nlp imports this module
    SolveOptions.from_dict(raw.get(SOLVER_SECTION) or {})
    return problem


UNITS = {
    "design.k_plus": "N·cm/rad", "design.k_minus": "N·cm/rad", "design.theta_low_deg": "deg",
    "design.damping": "N·cm·s/rad", "design.smoothing_rad": "rad", "design.k_stop": "N·cm/rad",
    "body.drag_N": "N", "body.drag_smoothing_cm_s": "cm/s", "medium.depth_scale": "-",
    "stroke.period_s": "s", "stroke.amplitude_deg": "deg", "mechanism.link_length_cm": "cm",
    "stroke.power_fraction": "–", "stroke.max_rate_deg_s": "deg/s", "stroke.max_torque_Ncm": "N·cm",
    "mechanism.plate_height_cm": "cm",
}


def unit_of(key: str) -> str:
    """Unit of a dotted problem field, for labels ('' when unknown)."""
    return UNITS.get(key, "")
