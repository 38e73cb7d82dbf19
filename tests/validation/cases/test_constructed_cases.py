"""The experiments' constructed cases are TOML files that validate like any case file."""

from __future__ import annotations

import math

import pytest

from magstab.errors import InputError
from magstab.validation.cases.config import CONSTRUCTED_DIR, config_from_dict, constructed_case, scenario_paths


def test_constructed_cases_are_files_outside_the_scenarios() -> None:
    names = sorted(p.stem for p in CONSTRUCTED_DIR.glob("*.toml"))
    assert names == ["cubesat-1u-hymu80", "law-check"]
    assert not set(names) & set(scenario_paths())


def test_each_validates_once_its_experiment_adds_what_it_varies() -> None:
    cfg = config_from_dict(constructed_case("cubesat-1u-hymu80"))
    assert cfg.kind == "passive" and len(cfg.rods) == 2
    assert math.sqrt(sum(w * w for w in cfg.initial.rate_rad_s)) == pytest.approx(math.radians(5.0), rel=1e-15)
    raw = constructed_case("law-check")
    raw["control"] = {"law": "bcross", "gain": 1e-6}
    assert config_from_dict(raw).control.law == "bcross"


def test_a_constructed_case_is_a_fresh_dict_and_an_unknown_one_an_error() -> None:
    a = constructed_case("law-check")
    a["orbit"]["altitude_km"] = 1.0
    assert constructed_case("law-check")["orbit"]["altitude_km"] == 550.0
    with pytest.raises(InputError, match="constructed case 'nope'.*law-check"):
        constructed_case("nope")
