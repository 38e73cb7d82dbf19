"""The generic TOML-table validator: messages name key, value and what is allowed; the schema recording."""

from __future__ import annotations

import math

import pytest

from magstab.errors import InputError
from magstab.validation.cases.config_table import Table, did_you_mean, recording_schema


def test_unknown_key_names_the_nearest_valid_key_and_lists_them() -> None:
    with pytest.raises(InputError) as exc:
        Table({"altitde_km": 700.0}, "orbit", ("altitude_km", "inclination_deg"), "case.toml: ")
    msg = str(exc.value)
    assert msg.startswith("case.toml: unknown key 'orbit.altitde_km'")
    assert "did you mean 'orbit.altitude_km'?" in msg and "altitude_km, inclination_deg" in msg


def test_number_messages_carry_key_value_range_and_unit() -> None:
    t = Table({"x": 2.0, "flag": True, "bad": float("nan")}, "run", ("x", "flag", "bad", "y"), "")
    assert t.number("x", lo=0.0, hi=3.0, unit="s") == 2.0
    with pytest.raises(InputError, match=r"run\.x = 2\.0: allowed: in \(0, 2\) \[s\]"):
        t.number("x", lo=0.0, hi=2.0, lo_open=True, hi_open=True, unit="s")
    with pytest.raises(InputError, match=r"run\.flag = True: expected a number"):
        t.number("flag")
    with pytest.raises(InputError, match="NaN and infinity are not allowed"):
        t.number("bad")
    with pytest.raises(InputError, match=r"missing key 'run\.y' \(>= 1 \[m\]\)"):
        t.number("y", lo=1.0, unit="m", required=True)
    assert t.number("y", 4.0) == 4.0


def test_string_choices_suggest_the_nearest() -> None:
    t = Table({"model": "direct-dipol"}, "field", ("model",), "")
    with pytest.raises(InputError, match=r"field\.model = 'direct-dipol': allowed: .*did you mean 'direct-dipole'"):
        t.string("model", choices=("direct-dipole", "igrf"))
    assert did_you_mean("zzz", ("direct-dipole",)) is None


def test_a_non_table_is_rejected_with_its_type() -> None:
    with pytest.raises(InputError, match=r"orbit: expected a table, got 3 \(int\)"):
        Table(3, "orbit", (), "")


def test_recording_schema_records_keys_and_accessors_and_restores() -> None:
    with recording_schema() as outer:
        with recording_schema() as log:
            t = Table({"a": 1.0}, "rods[2]", ("a", "b"), "")
            t.number("a", lo=0.0, unit="m")
        assert {"table": "rods[]", "key": "b"} in log
        assert any(e.get("kind") == "number" and e["unit"] == "m" and e["lo"] == 0.0 for e in log)
        assert outer == []  # the inner block recorded into its own list
        Table({}, "x", ("k",), "")
        assert outer == [{"table": "x", "key": "k"}]
    # outside any block nothing records (and nothing fails)
    Table({"a": math.pi}, "", ("a",), "").number("a")
