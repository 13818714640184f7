"""Problem files: YAML → frozen, validated dataclasses.

This is the only place where untyped data enters the tool. Every field is checked on load; an
error names the field by its dotted path, the accepted range and the value received, e.g.

    design.k_minus[2]: must be a finite number >= 0 N·cm/rad, got -3.0

Units throughout: cm, s, N, rad (stiffness N·cm/rad, torque N·cm, damping N·cm·s/rad).

Schema (every key is required unless marked optional; unknown keys are errors)::

    name: str
    mechanism: {links: int >= 2, link_length_cm: > 0, plate_height_cm: > 0}
    stroke:    {period_s: > 0, amplitude_deg: (0, 360]}
    design:    {spring: asymmetric | symmetric | hard_stop,
                k_plus, k_minus: number or list per passive joint [N·cm/rad], >= 0,
                theta_low_deg: number or list per passive joint [deg], in [-180, 0],
                damping: number or list per passive joint [N·cm·s/rad], >= 0,
                smoothing_rad: > 0 (δ of the smoothed spring), k_stop: > 0 [N·cm/rad]}
    body:      {drag_N: >= 0, drag_smoothing_cm_s: > 0}
    medium:    {law: granular | viscous, depth_scale: > 0,
                granular: {C_S: >= 0 [N/cm³], C_F: >= 0 [N/cm³], gamma0: (0, π/2) [rad],
                           z_mid_cm: > 0, eps_cm_s: > 0},
                viscous:  {C_par: >= 0 [N·s/cm²], C_perp: >= 0 [N·s/cm²]}}
    simulation: {cycles: int >= 1, steps_per_cycle: even int >= 4, newton_tol: > 0,
                 max_newton_iter: int >= 1, max_subdivisions: int >= 0}
    codesign:  optional, see codesign.nlp (free design fields and bounds)
"""
from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Union

import yaml

Number = Union[float, tuple]


class ProblemError(ValueError):
    """Bad problem input; the message names the field (dotted path), the accepted range and the value."""


# ---------------------------------------------------------------------------------------------
# field checks
def _fmt(value: Any) -> str:
    return repr(value) if not isinstance(value, str) else repr(value)


def _number(path: str, value: Any, *, lo=None, hi=None, lo_open=False, hi_open=False,
            unit: str = "") -> float:
    """A finite real number within [lo, hi] (open ends where asked)."""
    rng = _range_text(lo, hi, lo_open, hi_open, unit)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {_fmt(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {_fmt(value)}")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {_fmt(value)}")
    if hi is not None and (v > hi or (hi_open and v == hi)):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {_fmt(value)}")
    return v


def _integer(path: str, value: Any, *, lo: int, hi: int | None = None, even=False) -> int:
    rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
    kind = "an even integer" if even else "an integer"
    if isinstance(value, bool) or not isinstance(value, int) or value < lo or (
            hi is not None and value > hi) or (even and value % 2):
        raise ProblemError(f"{path}: must be {kind} {rng}, got {_fmt(value)}")
    return int(value)


def _range_text(lo, hi, lo_open, hi_open, unit) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}{u}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {hi:g}{u}"
    return u.strip()


def _choice(path: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ProblemError(f"{path}: must be one of {', '.join(allowed)}, got {_fmt(value)}")
    return value


def _per_joint(path: str, value: Any, **limits) -> Number:
    """A number, or a list with one number per passive joint (length checked by Problem)."""
    if isinstance(value, (list, tuple)):
        if len(value) == 0:
            raise ProblemError(f"{path}: must be a number or a non-empty list, got []")
        return tuple(_number(f"{path}[{i}]", v, **limits) for i, v in enumerate(value))
    return _number(path, value, **limits)


# ---------------------------------------------------------------------------------------------
# sections
@dataclass(frozen=True)
class Mechanism:
    """links: number of rigid links (joint 1 actuated, joints 2..links passive);
    link_length_cm: L [cm]; plate_height_cm: vertical extent h of each link [cm]."""
    links: int
    link_length_cm: float
    plate_height_cm: float

    def __post_init__(self):
        _integer("mechanism.links", self.links, lo=2, hi=50)
        _number("mechanism.link_length_cm", self.link_length_cm, lo=0, lo_open=True, unit="cm")
        _number("mechanism.plate_height_cm", self.plate_height_cm, lo=0, lo_open=True, unit="cm")

    @property
    def passive_joints(self) -> int:
        return self.links - 1


@dataclass(frozen=True)
class Stroke:
    """Triangle-wave stroke of link 1's absolute angle: 0 → amplitude → 0 in one period [s]."""
    period_s: float
    amplitude_deg: float = 180.0

    def __post_init__(self):
        _number("stroke.period_s", self.period_s, lo=0, lo_open=True, unit="s")
        _number("stroke.amplitude_deg", self.amplitude_deg, lo=0, hi=360, lo_open=True, unit="deg")


SPRINGS = ("asymmetric", "symmetric", "hard_stop")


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
        _choice("design.spring", self.spring, SPRINGS)
        for name in ("k_plus", "k_minus"):
            object.__setattr__(self, name, _per_joint(f"design.{name}", getattr(self, name),
                                                       lo=0, unit="N·cm/rad"))
        object.__setattr__(self, "theta_low_deg", _per_joint(
            "design.theta_low_deg", self.theta_low_deg, lo=-180, hi=0, unit="deg"))
        object.__setattr__(self, "damping", _per_joint("design.damping", self.damping, lo=0,
                                                        unit="N·cm·s/rad"))
        _number("design.smoothing_rad", self.smoothing_rad, lo=0, hi=1, lo_open=True, unit="rad")
        _number("design.k_stop", self.k_stop, lo=0, lo_open=True, unit="N·cm/rad")


@dataclass(frozen=True)
class Body:
    """Coulomb body drag F_body = −F_b ẋ/√(ẋ² + ε_b²): drag_N = F_b [N], drag_smoothing_cm_s = ε_b."""
    drag_N: float
    drag_smoothing_cm_s: float = 1.0

    def __post_init__(self):
        _number("body.drag_N", self.drag_N, lo=0, hi=1e4, unit="N")
        _number("body.drag_smoothing_cm_s", self.drag_smoothing_cm_s, lo=0, lo_open=True,
                unit="cm/s")


@dataclass(frozen=True)
class Granular:
    """gRFT coefficients per unit depth: C_S, C_F [N/cm³], γ0 [rad]; z_mid [cm]; ε [cm/s]."""
    C_S: float
    C_F: float
    gamma0: float
    z_mid_cm: float
    eps_cm_s: float = 1.0

    def __post_init__(self):
        _number("medium.granular.C_S", self.C_S, lo=0, unit="N/cm³")
        _number("medium.granular.C_F", self.C_F, lo=0, unit="N/cm³")
        _number("medium.granular.gamma0", self.gamma0, lo=0, hi=math.pi / 2, lo_open=True,
                hi_open=True, unit="rad")
        _number("medium.granular.z_mid_cm", self.z_mid_cm, lo=0, lo_open=True, unit="cm")
        _number("medium.granular.eps_cm_s", self.eps_cm_s, lo=0, lo_open=True, unit="cm/s")


@dataclass(frozen=True)
class Viscous:
    """Linear (low-Reynolds-number) resistive-force coefficients per unit length [N·s/cm²]."""
    C_par: float
    C_perp: float

    def __post_init__(self):
        _number("medium.viscous.C_par", self.C_par, lo=0, unit="N·s/cm²")
        _number("medium.viscous.C_perp", self.C_perp, lo=0, unit="N·s/cm²")


MEDIA = ("granular", "viscous")


@dataclass(frozen=True)
class Medium:
    """law: which force law acts; depth_scale: s = z_target / z_reference multiplies every medium
    force (for the viscous law it is a plain force scale)."""
    law: str
    depth_scale: float
    granular: Granular | None = None
    viscous: Viscous | None = None

    def __post_init__(self):
        _choice("medium.law", self.law, MEDIA)
        _number("medium.depth_scale", self.depth_scale, lo=0, hi=100, lo_open=True)
        if getattr(self, self.law) is None:
            raise ProblemError(f"medium.{self.law}: required when medium.law is {self.law!r}, "
                               f"got nothing")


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
        _integer("simulation.cycles", self.cycles, lo=1, hi=100000)
        _integer("simulation.steps_per_cycle", self.steps_per_cycle, lo=4, hi=10**7, even=True)
        _number("simulation.newton_tol", self.newton_tol, lo=0, hi=1e-3, lo_open=True)
        _integer("simulation.max_newton_iter", self.max_newton_iter, lo=1, hi=10000)
        _integer("simulation.max_subdivisions", self.max_subdivisions, lo=0, hi=30)


FREE_FIELDS = ("design.k_plus", "design.k_minus", "design.damping", "design.theta_low_deg")
DEFAULT_BOUNDS = {"design.k_plus": (0.0, 700.0), "design.k_minus": (0.0, 700.0),
                  "design.damping": (0.0, 1.0), "design.theta_low_deg": (-90.0, 0.0)}
OBJECTIVES = ("max_displacement", "min_torque_cost")


@dataclass(frozen=True)
class Codesign:
    """Settings of the periodic-cycle co-design NLP (see :mod:`codesign.nlp`).

    free : design fields the NLP chooses (a scalar field frees one uniform value, a list one value
        per joint); bounds : {field: [lo, hi]} in the field's unit (default: the paper's
        [0, 700] N·cm/rad for stiffness, [-90, 0] deg for θ_low, [0, 1] N·cm·s/rad for damping);
    objective : max_displacement (per cycle) or min_torque_cost (⟨T²⟩);
    torque_budget_N2cm2 : with max_displacement, the constraint ⟨T²⟩ ≤ budget;
    min_displacement_cm : with min_torque_cost, the constraint Δx ≥ this;
    steps_per_cycle : the NLP's time grid (even); multistart : extra seeded starting designs;
    seed : their seed; verify_rel_tol : re-simulation agreement needed for `verified`, relative to
        max(|Δx|, verify_floor_cm) for the displacement (a relative test of a displacement that is
        zero to round-off, e.g. of symmetric springs, is meaningless without a floor);
    ipopt : extra IPOPT options (name → value), passed through.
    """
    free: tuple = ()
    bounds: Mapping[str, Any] = field(default_factory=dict)
    objective: str = "max_displacement"
    torque_budget_N2cm2: float | None = None
    min_displacement_cm: float | None = None
    steps_per_cycle: int = 400
    multistart: int = 0
    seed: int = 0
    verify_rel_tol: float = 0.01
    verify_floor_cm: float = 0.01
    ipopt: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        free = self.free
        if isinstance(free, str):
            free = (free,)
        if not isinstance(free, (list, tuple)):
            raise ProblemError(f"codesign.free: must be a list of fields from "
                               f"{', '.join(FREE_FIELDS)}, got {_fmt(free)}")
        for i, f in enumerate(free):
            _choice(f"codesign.free[{i}]", f, FREE_FIELDS)
        if len(set(free)) != len(free):
            raise ProblemError(f"codesign.free: lists a field twice, got {list(free)}")
        object.__setattr__(self, "free", tuple(free))
        if not isinstance(self.bounds, Mapping):
            raise ProblemError(f"codesign.bounds: must be a mapping field -> [lo, hi], "
                               f"got {_fmt(self.bounds)}")
        bounds = dict(DEFAULT_BOUNDS)
        for key, b in self.bounds.items():
            path = f"codesign.bounds.{key}"
            _choice(path, key, FREE_FIELDS)
            if not isinstance(b, (list, tuple)) or len(b) != 2:
                raise ProblemError(f"{path}: must be [lo, hi], got {_fmt(b)}")
            lo, hi = DEFAULT_BOUNDS[key]
            unit = UNITS.get(key, "")
            blo = _number(f"{path}[0]", b[0], lo=lo, hi=hi, unit=unit)
            bhi = _number(f"{path}[1]", b[1], lo=blo, hi=hi, unit=unit)
            if bhi <= blo:
                raise ProblemError(f"{path}: must have lo < hi, got {list(b)}")
            bounds[key] = (blo, bhi)
        object.__setattr__(self, "bounds", bounds)
        _choice("codesign.objective", self.objective, OBJECTIVES)
        if self.torque_budget_N2cm2 is not None:
            _number("codesign.torque_budget_N2cm2", self.torque_budget_N2cm2, lo=0, lo_open=True,
                    unit="N²·cm²")
        if self.min_displacement_cm is not None:
            _number("codesign.min_displacement_cm", self.min_displacement_cm, unit="cm")
        if self.objective == "min_torque_cost" and self.torque_budget_N2cm2 is not None:
            raise ProblemError("codesign.torque_budget_N2cm2: goes with objective "
                               "max_displacement, got it with min_torque_cost")
        if self.objective == "max_displacement" and self.min_displacement_cm is not None:
            raise ProblemError("codesign.min_displacement_cm: goes with objective "
                               "min_torque_cost, got it with max_displacement")
        _integer("codesign.steps_per_cycle", self.steps_per_cycle, lo=4, hi=100000, even=True)
        _integer("codesign.multistart", self.multistart, lo=0, hi=1000)
        _integer("codesign.seed", self.seed, lo=0)
        _number("codesign.verify_rel_tol", self.verify_rel_tol, lo=0, hi=1, lo_open=True)
        _number("codesign.verify_floor_cm", self.verify_floor_cm, lo=0, hi=1, unit="cm")
        if not isinstance(self.ipopt, Mapping) or not all(isinstance(k, str) for k in self.ipopt):
            raise ProblemError(f"codesign.ipopt: must be a mapping of IPOPT option names to "
                               f"values, got {_fmt(self.ipopt)}")
        object.__setattr__(self, "ipopt", dict(self.ipopt))


@dataclass(frozen=True)
class Problem:
    name: str
    mechanism: Mechanism
    stroke: Stroke
    design: Design
    body: Body
    medium: Medium
    simulation: Simulation
    codesign: Codesign = field(default_factory=Codesign)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ProblemError(f"name: must be a non-empty string, got {_fmt(self.name)}")
        m = self.mechanism.passive_joints
        d = self.design
        for fname in ("k_plus", "k_minus", "theta_low_deg", "damping"):
            v = getattr(d, fname)
            if isinstance(v, tuple) and len(v) != m:
                raise ProblemError(f"design.{fname}: must be a number or a list of {m} values "
                                   f"(one per passive joint), got a list of {len(v)}")
        if d.spring == "symmetric" and self.joint_values("k_plus") != self.joint_values("k_minus"):
            raise ProblemError(f"design.k_minus: must equal design.k_plus for a symmetric spring, "
                               f"got k_plus={d.k_plus!r}, k_minus={d.k_minus!r}")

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
        return conv(dataclasses.asdict(self))

    def replace(self, **changes) -> "Problem":
        """A copy with dotted-path overrides, re-validated: ``p.replace(**{"body.drag_N": 2})``."""
        raw = self.to_dict()
        for key, value in changes.items():
            _set_dotted(raw, key, value)
        return problem_from_dict(raw)


# ---------------------------------------------------------------------------------------------
# loading
_SECTIONS = {"mechanism": Mechanism, "stroke": Stroke, "design": Design, "body": Body,
             "simulation": Simulation}


def _build(cls, raw: Any, path: str):
    if not isinstance(raw, Mapping):
        raise ProblemError(f"{path}: must be a mapping of fields, got {_fmt(raw)}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise ProblemError(f"{path}.{unknown[0]}: unknown key (accepted: {', '.join(fields)})")
    missing = [n for n, f in fields.items() if n not in raw and f.default is dataclasses.MISSING
               and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ProblemError(f"{path}.{missing[0]}: required field is missing")
    return cls(**raw)


def _build_medium(raw: Any) -> Medium:
    if not isinstance(raw, Mapping):
        raise ProblemError(f"medium: must be a mapping of fields, got {_fmt(raw)}")
    raw = dict(raw)
    for key, cls in (("granular", Granular), ("viscous", Viscous)):
        if raw.get(key) is not None:
            raw[key] = _build(cls, raw[key], f"medium.{key}")
    return _build(Medium, raw, "medium")


def problem_from_dict(raw: Any) -> Problem:
    """Validate a parsed problem mapping into a :class:`Problem` (raises :class:`ProblemError`)."""
    if not isinstance(raw, Mapping):
        raise ProblemError(f"(top level): must be a mapping of sections, got {_fmt(raw)}")
    top = {f.name for f in dataclasses.fields(Problem)}
    unknown = sorted(set(raw) - top)
    if unknown:
        raise ProblemError(f"{unknown[0]}: unknown key (accepted: {', '.join(sorted(top))})")
    for key in top - {"codesign"}:
        if key not in raw:
            raise ProblemError(f"{key}: required field is missing")
    kwargs = {k: _build(cls, raw[k], k) for k, cls in _SECTIONS.items()}
    kwargs["medium"] = _build_medium(raw["medium"])
    codesign = _build(Codesign, copy.deepcopy(raw.get("codesign") or {}), "codesign")
    return Problem(name=raw["name"], codesign=codesign, **kwargs)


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
        parsed = yaml.safe_load(value)
    except yaml.YAMLError as exc:
        raise ProblemError(f"{key}: value {value!r} is not valid YAML ({exc})") from None
    return key, parsed


def load_problem(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Problem:
    """Read a problem YAML file, apply ``dotted.key=VALUE`` overrides, validate."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ProblemError(f"{path}: cannot read problem file ({exc.strerror})") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ProblemError(f"{path}: malformed YAML ({exc})") from None
    if raw is None:
        raise ProblemError(f"{path}: empty problem file")
    if not isinstance(raw, dict):
        raise ProblemError(f"(top level): must be a mapping of sections, got {_fmt(raw)}")
    for item in overrides:
        key, value = parse_override(item)
        _set_dotted(raw, key, value)
    return problem_from_dict(raw)


UNITS = {
    "design.k_plus": "N·cm/rad", "design.k_minus": "N·cm/rad", "design.theta_low_deg": "deg",
    "design.damping": "N·cm·s/rad", "design.smoothing_rad": "rad", "design.k_stop": "N·cm/rad",
    "body.drag_N": "N", "body.drag_smoothing_cm_s": "cm/s", "medium.depth_scale": "-",
    "stroke.period_s": "s", "stroke.amplitude_deg": "deg", "mechanism.link_length_cm": "cm",
    "mechanism.plate_height_cm": "cm",
}


def unit_of(key: str) -> str:
    """Unit of a dotted problem field, for labels ('' when unknown)."""
    return UNITS.get(key, "")
