"""The parts protocol: declared keys are read, checked and recorded like keys read by hand."""

from __future__ import annotations

import pytest

from magstab.errors import InputError
from magstab.numeric.parts import ConfigKey, Registry
from magstab.validation.cases.config_table import Table

KEYS = (
    ConfigKey("gain", "number", unit="N m s", lo=0.0, lo_open=True, required=True, meaning="k"),
    ConfigKey("axis", "vector3", default=(0.0, 0.0, 1.0), meaning="spin axis"),
    ConfigKey("mode", "string", default="a", choices=("a", "b"), meaning="mode"),
    ConfigKey("n", "integer", default=3, lo=1, hi=9, meaning="count"),
    ConfigKey("on", "boolean", default=False, meaning="switch"),
)


def table(raw: dict) -> Table:
    return Table(raw, "control", [k.name for k in KEYS], "case.toml: ")


def test_declared_keys_are_read_with_defaults() -> None:
    assert table({"gain": 2.0}).read_all(KEYS) == {"gain": 2.0, "axis": (0.0, 0.0, 1.0), "mode": "a", "n": 3,
                                                   "on": False}


@pytest.mark.parametrize("raw, words", [
    ({}, ["control.gain", "missing"]),
    ({"gain": -1.0}, ["control.gain", "-1", "> 0"]),
    ({"gain": 1.0, "mode": "c"}, ["control.mode", "'a'"]),
    ({"gain": 1.0, "n": 10}, ["control.n", "10"]),
    ({"gain": 1.0, "axis": [1, 2]}, ["control.axis", "3 numbers"]),
    ({"gain": 1.0, "gian": 1.0}, ["gian", "did you mean"]),
])
def test_bad_values_name_the_key_the_value_and_what_is_allowed(raw: dict, words: list[str]) -> None:
    with pytest.raises(InputError) as e:
        table(raw).read_all(KEYS)
    for w in words:
        assert w in str(e.value)


def test_registry_names_the_allowed_parts_on_a_miss() -> None:
    reg: Registry[type] = Registry("widget")

    @reg.register
    class A:
        name = "a"

    assert reg.get_part("a") is A and list(reg) == ["a"]
    with pytest.raises(InputError, match="widget 'b' is not known; one of a"):
        reg.get_part("b")
    with pytest.raises(ValueError):
        reg.register(type("B", (), {"name": "a"}))
    reg.unregister("a")
    assert len(reg) == 0


def test_a_required_key_with_a_default_is_a_programming_error() -> None:
    with pytest.raises(ValueError):
        ConfigKey("x", "number", required=True, default=1.0)
