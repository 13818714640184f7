"""Field checks shared by every validated section (problem, media laws, solver options).

Each check returns the value converted (float, int, tuple) or raises :class:`ProblemError` whose
message names the field by its dotted path, the accepted range with its unit and the value
received, in one line, e.g. ``design.k_minus[2]: must be a finite number >= 0 N·cm/rad, got -3.0``.
"""
from __future__ import annotations

import math
from typing import Any, Union

Number = Union[float, tuple]


class ProblemError(ValueError):
    """Bad problem input; the message names the field (dotted path), the accepted range and the value."""


# ---------------------------------------------------------------------------------------------
# field checks
def fmt(value: Any) -> str:
    return repr(value) if not isinstance(value, str) else repr(value)


def number(path: str, value: Any, *, lo=None, hi=None, lo_open=False, hi_open=False,
            unit: str = "") -> float:
    """A finite real number within [lo, hi] (open ends where asked)."""
    rng = range_text(lo, hi, lo_open, hi_open, unit)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {fmt(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {fmt(value)}")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {fmt(value)}")
    if hi is not None and (v > hi or (hi_open and v == hi)):
        raise ProblemError(f"{path}: must be a finite number {rng}, got {fmt(value)}")
    return v


def integer(path: str, value: Any, *, lo: int, hi: int | None = None, even=False) -> int:
    rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
    kind = "an even integer" if even else "an integer"
    if isinstance(value, bool) or not isinstance(value, int) or value < lo or (
            hi is not None and value > hi) or (even and value % 2):
        raise ProblemError(f"{path}: must be {kind} {rng}, got {fmt(value)}")
    return int(value)


def range_text(lo, hi, lo_open, hi_open, unit) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}{u}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {hi:g}{u}"
    return u.strip()


def choice(path: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ProblemError(f"{path}: must be one of {', '.join(allowed)}, got {fmt(value)}")
    return value


def per_joint(path: str, value: Any, **limits) -> Number:
    """A number, or a list with one number per passive joint (length checked by Problem)."""
    if isinstance(value, (list, tuple)):
        if len(value) == 0:
            raise ProblemError(f"{path}: must be a number or a non-empty list, got []")
        return tuple(number(f"{path}[{i}]", v, **limits) for i, v in enumerate(value))
    return number(path, value, **limits)




def build(cls, raw: Any, path: str):
    """A validated dataclass ``cls`` from a mapping: unknown keys and missing required fields
    are errors naming the dotted field; the dataclass's ``__post_init__`` checks the values."""
    import dataclasses
    from collections.abc import Mapping
    if not isinstance(raw, Mapping):
        raise ProblemError(f"{path}: must be a mapping of fields, got {fmt(raw)}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise ProblemError(f"{path}.{unknown[0]}: unknown key (accepted: {', '.join(fields)})")
    missing = [n for n, f in fields.items() if n not in raw and f.default is dataclasses.MISSING
               and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ProblemError(f"{path}.{missing[0]}: required field is missing")
    return cls(**raw)


def lookup(registry: dict, path: str, name: Any):
    """``registry[name]``, or a one-line error that lists the registered names."""
    if not isinstance(name, str) or name not in registry:
        raise ProblemError(f"{path}: must be one of {', '.join(registry)}, got {fmt(name)}")
    return registry[name]


# ---------------------------------------------------------------------------------------------
# YAML: numbers in scientific notation are numbers; a key given twice is an error
import re as _re  # noqa: E402

import yaml as _yaml  # noqa: E402


class _Loader(_yaml.SafeLoader):
    """SafeLoader that reads 1e3, 2.5E-4, 1e+20 as floats (YAML 1.1 wants a dot: "1e3" would
    be the string '1e3') and refuses duplicate keys (YAML keeps the last one silently)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise _yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    _re.compile(r"""^[-+]?(?:[0-9][0-9_]*\.?[0-9_]*|\.[0-9_]+)[eE][-+]?[0-9]+$"""),
    list("-+0123456789."))


def load_yaml(text: str):
    """Parse YAML text with :class:`_Loader` (raises yaml.YAMLError on bad input)."""
    return _yaml.load(text, Loader=_Loader)
