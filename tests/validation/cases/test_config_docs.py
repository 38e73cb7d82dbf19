"""The case-file reference comes from the validator: no key without a meaning, no meaning without
a key, and the committed docs/config.md is current."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from magstab.validation.cases import config as C
from magstab.validation.cases.config_docs import MEANINGS, part_keys, record_schema, schema_markdown

DOCS = Path(__file__).resolve().parents[3] / "docs" / "config.md"


def test_every_accepted_key_has_a_meaning_and_every_meaning_a_key() -> None:
    schema = record_schema()
    assert sorted(k for k in schema if k not in MEANINGS) == []
    assert sorted(k for k in MEANINGS if k not in schema) == []
    # the validator's own lists of accepted keys are all reached by the recording
    for k in C._ROD_KEYS:
        assert f"rods[].{k}" in schema
    for k in C._MATERIAL_KEYS:
        assert f"rods[].material.{k}" in schema
    for k in C._TOP_KEYS:
        assert k in schema


def test_units_defaults_and_ranges_are_the_validators() -> None:
    s = record_schema()
    assert s["orbit.altitude_km"] == {"kind": "number", "unit": "km", "range": ">= 100, <= 100000", "required": True}
    assert s["run.step_s"]["unit"] == "s" and s["run.step_s"]["required"]
    assert "control.max_dipole_A_m2" not in s  # a law's own key: documented from its KEYS
    laws = part_keys()
    assert laws["control.law = 'bcross' (B-cross)"]["control.gain"]["unit"] == "N m s"
    assert laws["control.law = 'bdot' (-Bdot)"]["control.gain"]["unit"] == "A m^2 s / T"
    assert laws["control.law = 'bdot-sign' (sign (bang-bang) -Bdot)"]["control.max_dipole_A_m2"]["required"]
    assert "igrf" in s["field.model"]["choices"]


def test_every_part_key_has_a_meaning() -> None:
    for choice, keys in part_keys().items():
        for name, rec in keys.items():
            assert rec["meaning"].strip(), f"{choice}: {name} has no meaning"


def test_committed_reference_is_current() -> None:
    assert DOCS.read_text() == schema_markdown(), "run: magstab check-config --schema > docs/config.md"
    run = subprocess.run([sys.executable, "-m", "magstab.cli", "check-config", "--schema"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and run.stdout == DOCS.read_text()


def test_an_inline_material_reports_every_problem_at_once(tmp_path: Path) -> None:
    from magstab.validation.cases.starter_cases import STARTERS

    text = STARTERS["passive"].replace('material = "79NM"', 'material = { coercive_A_m = -1.0 }', 1)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    run = subprocess.run([sys.executable, "-m", "magstab.cli", "check-config", str(path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    err = run.stderr
    # flatley-henretty (the starter's model) needs H_c, B_s and B_r or mu_r_max, not the permeabilities
    assert "3 problems" in err and len(err.strip().splitlines()) == 1
    for key in ("remanence_T or mu_r_max", "saturation_T", "coercive_A_m = -1.0"):
        assert key in err
    assert "mu_r_initial" not in err
