"""Dotted case-file keys, one piece for the sweep's --vary and the API's Case.with_values: paths,
list entries, material aliases and presets, and messages that name the key as the caller does."""

from __future__ import annotations

import pytest

import magstab
from magstab.errors import InputError
from magstab.validation.cases.key_paths import canonical_path, key_text, parse_key, set_key


def test_paths_and_their_text_round_trip() -> None:
    for key in ("control.gain", "satellite.inertia_kg_m2[2]", "rods[0].material.Hc", "a.b[1][2]"):
        assert key_text(parse_key(key)) == key
    assert canonical_path(parse_key("rods[1].material.Bs")) == ("rods", 1, "material", "saturation_T")


def test_messages_name_the_key_as_the_caller_does() -> None:
    with pytest.raises(InputError, match=r"^--vary: KEY = 'control\.\.gain': '' is not a key name"):
        parse_key("control..gain")
    with pytest.raises(InputError, match=r"^key = 'control\.\.gain': '' is not a key name"):
        parse_key("control..gain", where="key")


def test_with_values_takes_every_key_a_sweep_takes() -> None:
    case = magstab.load("munin-5.2-final")
    assert isinstance(case.raw["rods"][0]["material"], str)  # a preset
    changed = case.with_values({"rods[0].material.Hc": 5.0})
    assert changed.config.rods[0].material.coercive_A_m == 5.0  # the preset is the base, Hc replaced
    assert changed.config.rods[0].material.saturation_T == case.config.rods[0].material.saturation_T
    assert changed.config.rods[1].material == case.config.rods[1].material
    assert isinstance(case.raw["rods"][0]["material"], str)  # the original is unchanged
    diagonal = magstab.load("bdot-polar-75-direct")
    assert diagonal.with_values({"satellite.inertia_kg_m2[2]": 2.2}).config.satellite.inertia[2][2] == 2.2


def test_with_values_refuses_a_path_through_a_value_naming_the_key() -> None:
    case = magstab.load("bdot-polar-75-direct")
    with pytest.raises(InputError, match=r"^key = 'control\.gain\.x': control\.gain is not a table"):
        case.with_values({"control.gain.x": 1.0})
    with pytest.raises(InputError, match=r"^key = 'satellite\.inertia_kg_m2\[5\]': .* has 3 entries"):
        case.with_values({"satellite.inertia_kg_m2[5]": 1.0})


def test_set_key_creates_what_the_file_omits() -> None:
    case = magstab.load("bdot-polar-75-direct")
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in case.raw.items()}
    raw.get("initial", {}).pop("rate_orbital", None)
    set_key(raw, ("initial", "rate_orbital", 1), 3.0, case.config)
    assert raw["initial"]["rate_orbital"][1] == 3.0
    assert len(raw["initial"]["rate_orbital"]) == 3
