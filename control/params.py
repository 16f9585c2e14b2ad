"""Validated parameter dataclasses: one frozen dataclass per component, one rule (type + range or choices) per field.

A component declares its settings as fields made with :func:`param` (default, rule, one line of documentation)
and calls :func:`check_fields` in ``__post_init__``; :func:`from_mapping` builds it from a version file's section.
Every problem is a :class:`ParamError` that names the full key (``skills.hit.hit_speed must be in [0.1, 3.0], got
5.0``), so that a typo in a version file fails at load time instead of silently running with a default. The
dataclass default is the shipped value: a version file holds only what differs from it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, Field, dataclass, field, fields, is_dataclass
from typing import Any, TypeVar


class ParamError(ValueError):
    """A parameter with an unknown name, a wrong type or a value outside its rule."""


@dataclass(frozen=True)
class Rule:
    """What a field accepts: ``kind`` (float, int, bool or str), a range [low, high] for numbers (``open_low`` /
    ``open_high`` exclude that end), the allowed ``choices`` for strings (none: any non-empty string, e.g. a path);
    ``nullable`` also accepts None."""

    kind: type
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    nullable: bool = False
    open_low: bool = False
    open_high: bool = False

    def __post_init__(self) -> None:
        if self.kind not in (float, int, bool, str):
            raise TypeError(f"a rule's kind is float, int, bool or str, got {self.kind!r}")
        if self.kind in (float, int) and (self.low is None or self.high is None or self.low > self.high):
            raise TypeError(f"a number rule needs low <= high, got [{self.low}, {self.high}]")

    def describe(self) -> str:
        """The rule in words, as the error messages and docs tables state it."""
        if self.kind is bool:
            words = "true or false"
        elif self.kind is str:
            words = "one of " + ", ".join(repr(c) for c in self.choices) if self.choices else "a non-empty string"
        else:
            name = "an integer" if self.kind is int else "a number"
            words = f"{name} in {self._interval()}"
        return f"null or {words}" if self.nullable else words

    def _interval(self) -> str:
        return f"{'(' if self.open_low else '['}{self.low}, {self.high}{')' if self.open_high else ']'}"

    def _inside(self, value: float) -> bool:
        above = value > self.low if self.open_low else value >= self.low
        below = value < self.high if self.open_high else value <= self.high
        return above and below

    def check(self, name: str, value: Any) -> Any:
        """``value`` if it satisfies the rule (an int given for a float field becomes a float), else ParamError."""
        if value is None:
            if self.nullable:
                return None
            raise ParamError(f"{name} must be {self.describe()}, got None")
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ParamError(f"{name} must be true or false, got {value!r}")
            return value
        if self.kind is str:
            if not isinstance(value, str) or not value or (self.choices and value not in self.choices):
                raise ParamError(f"{name} must be {self.describe()}, got {value!r}")
            return value
        # bool is an int subclass: a flag is not a number
        numeric = (int,) if self.kind is int else (int, float)
        if isinstance(value, bool) or not isinstance(value, numeric):
            kind = "an integer" if self.kind is int else "a number"
            raise ParamError(f"{name} must be {kind}, got {value!r}")
        if not math.isfinite(value) or not self._inside(value):
            raise ParamError(f"{name} must be in {self._interval()}, got {value!r}")
        return float(value) if self.kind is float else value


def number(low: float, high: float, nullable: bool = False, open_low: bool = False,
           open_high: bool = False) -> Rule:
    """A float in [low, high] (an open end excluded)."""
    return Rule(float, low, high, nullable=nullable, open_low=open_low, open_high=open_high)


def integer(low: int, high: int) -> Rule:
    """An int in [low, high]."""
    return Rule(int, low, high)


def flag() -> Rule:
    """A bool."""
    return Rule(bool)


def choice(*options: str, nullable: bool = False) -> Rule:
    """One of the given strings."""
    return Rule(str, choices=tuple(options), nullable=nullable)


def text() -> Rule:
    """Any non-empty string (a path)."""
    return Rule(str)


#: the default of a field that has none (a learned skill's checkpoint)
REQUIRED: Any = MISSING


def param(default: Any, rule: Rule, doc: str) -> Any:
    """A dataclass field with its rule and its one-line documentation (the docs tables are made from both);
    ``REQUIRED`` as the default makes the field required."""
    if default is REQUIRED:
        return field(metadata={"rule": rule, "doc": doc})
    rule.check("default", default)  # a default outside its own rule is a programming error
    return field(default=default, metadata={"rule": rule, "doc": doc})


P = TypeVar("P")


def _rule(f: Field) -> Rule:
    rule = f.metadata.get("rule")
    if not isinstance(rule, Rule):
        raise TypeError(f"field {f.name!r} has no rule: declare it with control.params.param")
    return rule


def check_fields(obj: Any) -> None:
    """Validate every field of a frozen parameter dataclass in place (its ``__post_init__`` calls this)."""
    section = getattr(obj, "section", type(obj).__name__)
    for f in fields(obj):
        value = _rule(f).check(f"{section}.{f.name}", getattr(obj, f.name))
        object.__setattr__(obj, f.name, value)  # frozen: the int -> float promotion goes through object


def from_mapping(cls: type[P], values: Mapping[str, Any] | None, section: str | None = None) -> P:
    """``cls`` with the defaults updated by ``values`` (a version file's section); unknown keys are errors."""
    section = section or getattr(cls, "section", cls.__name__)
    if values is None:
        values = {}
    if not isinstance(values, Mapping):
        raise ParamError(f"{section} must be a mapping, got {values!r}")
    known = {f.name for f in fields(cls)}
    for key in values:
        if key not in known:
            raise ParamError(f"unknown parameter '{section}.{key}'; valid: {sorted(known)}")
    for f in fields(cls):
        if f.default is MISSING and f.default_factory is MISSING and f.name not in values:
            raise ParamError(f"{section}.{f.name} is required")
    return cls(**values)


def differences(obj: Any) -> dict[str, Any]:
    """The fields of ``obj`` whose value differs from the dataclass default (what a version file has to say)."""
    out = {}
    for f in fields(obj):
        value = getattr(obj, f.name)
        if f.default is not MISSING:
            default = f.default
        elif f.default_factory is not MISSING:
            default = f.default_factory()
        else:  # a required field always says something
            out[f.name] = value
            continue
        if value != default:
            out[f.name] = value
    return out


def markdown_table(cls: type) -> str:
    """A Markdown table of the fields of ``cls``: key, default, rule, meaning (docs/agent.md is made from these)."""
    if not is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    section = getattr(cls, "section", cls.__name__)
    lines = [f"`{section}`", "", "| key | default | accepts | meaning |", "|---|---|---|---|"]
    for f in fields(cls):
        if f.default is MISSING:
            default = "required"
        elif isinstance(f.default, bool) or f.default is None:
            default = {None: "null", True: "true", False: "false"}[f.default]
        else:
            default = str(f.default)
        lines.append(f"| `{f.name}` | {default} | {_rule(f).describe()} | {f.metadata['doc']} |")
    return "\n".join(lines)
