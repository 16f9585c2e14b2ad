"""The parameter dataclasses' rules: each kind of rule accepts what it should and names the key when it refuses."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import pytest

from control.params import (
    REQUIRED,
    ParamError,
    Rule,
    check_fields,
    choice,
    differences,
    flag,
    from_mapping,
    integer,
    markdown_table,
    number,
    param,
    text,
)


@dataclass(frozen=True)
class Example:
    """A component with one field of every kind."""

    section: ClassVar[str] = "example"

    path: str = param(REQUIRED, text(), "a file")
    speed: float = param(0.5, number(0.0, 2.0), "[m/s] a speed")
    steps: int = param(3, integer(1, 10), "a count")
    enabled: bool = param(True, flag(), "a switch")
    mode: str = param("fast", choice("fast", "slow"), "a mode")
    limit: float | None = param(None, number(0.0, 1.0, nullable=True), "an optional bound")
    share: float = param(1.0, number(0.0, 1.0, open_low=True), "a positive share")

    def __post_init__(self) -> None:
        check_fields(self)


@pytest.mark.parametrize(("values", "message"), [
    ({"speed": 2.5}, r"example\.speed must be in \[0\.0, 2\.0\], got 2\.5"),
    ({"speed": -0.1}, r"example\.speed must be in \[0\.0, 2\.0\], got -0\.1"),
    ({"speed": float("nan")}, r"example\.speed must be in"),
    ({"speed": "fast"}, r"example\.speed must be a number, got 'fast'"),
    ({"speed": True}, r"example\.speed must be a number, got True"),
    ({"speed": None}, r"example\.speed must be a number in \[0\.0, 2\.0\], got None"),
    ({"steps": 2.0}, r"example\.steps must be an integer, got 2\.0"),
    ({"steps": 11}, r"example\.steps must be in \[1, 10\], got 11"),
    ({"enabled": 1}, r"example\.enabled must be true or false, got 1"),
    ({"mode": "medium"}, r"example\.mode must be one of 'fast', 'slow', got 'medium'"),
    ({"path": ""}, r"example\.path must be a non-empty string"),
    ({"path": 3}, r"example\.path must be a non-empty string"),
    ({"limit": 1.5}, r"example\.limit must be in \[0\.0, 1\.0\]"),
    ({"share": 0.0}, r"example\.share must be in \(0\.0, 1\.0\], got 0\.0"),
])
def test_each_rule_refuses_with_the_key_and_the_value(values: dict, message: str) -> None:
    with pytest.raises(ParamError, match=message):
        from_mapping(Example, {"path": "a.zip", **values})


def test_unknown_and_missing_keys() -> None:
    with pytest.raises(ParamError, match=r"unknown parameter 'example\.sped'; valid: \['enabled', 'limit'"):
        from_mapping(Example, {"path": "a.zip", "sped": 1.0})
    with pytest.raises(ParamError, match=r"example\.path is required"):
        from_mapping(Example, {})
    with pytest.raises(ParamError, match="example must be a mapping"):
        from_mapping(Example, [1, 2])  # type: ignore[arg-type]
    with pytest.raises(ParamError, match=r"unknown parameter 'skills\.x\.sped'"):
        from_mapping(Example, {"path": "a", "sped": 1.0}, "skills.x")


def test_accepted_values_an_int_for_a_float_and_the_differences() -> None:
    e = from_mapping(Example, {"path": "a.zip", "speed": 1, "limit": None, "mode": "slow"})
    assert e.speed == 1.0 and isinstance(e.speed, float)
    assert differences(e) == {"path": "a.zip", "speed": 1.0, "mode": "slow"}
    assert differences(Example("a.zip")) == {"path": "a.zip"}
    with pytest.raises(ParamError, match=r"example\.steps must be in"):
        Example("a.zip", steps=0)  # direct construction is checked the same way


def test_a_default_outside_its_own_rule_and_a_malformed_rule_are_refused_at_definition() -> None:
    with pytest.raises(ParamError, match="default must be in"):
        param(5.0, number(0.0, 1.0), "out of range")
    with pytest.raises(TypeError, match="low <= high"):
        number(1.0, 0.0)
    with pytest.raises(TypeError, match="kind is float, int, bool or str"):
        Rule(list)


def test_markdown_table_lists_every_field_with_its_rule() -> None:
    table = markdown_table(Example)
    assert table.splitlines()[0] == "`example`"
    assert "| `path` | required | a non-empty string | a file |" in table
    assert "| `speed` | 0.5 | a number in [0.0, 2.0] | [m/s] a speed |" in table
    assert "| `enabled` | true | true or false | a switch |" in table
    assert "| `limit` | null | null or a number in [0.0, 1.0] | an optional bound |" in table
    assert "| `share` | 1.0 | a number in (0.0, 1.0] | a positive share |" in table
    assert len(table.splitlines()) == 4 + 7
