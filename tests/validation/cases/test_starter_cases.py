"""`magstab init`: starter cases that validate as written; warnings for values in a wrong unit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from magstab.errors import InputError
from magstab.validation.cases.config import load_config
from magstab.validation.cases.starter_cases import STARTERS, unit_warnings, write_starter


@pytest.mark.parametrize("kind", sorted(STARTERS))
def test_starters_validate_and_are_never_written_over(tmp_path: Path, kind: str) -> None:
    path = write_starter(kind, tmp_path / "case.toml")
    cfg = load_config(path)
    assert cfg.kind == kind
    assert unit_warnings(cfg) == []
    path.write_text("mine")
    with pytest.raises(InputError, match="never replaces"):
        write_starter(kind, path)
    assert path.read_text() == "mine"


def test_init_command(tmp_path: Path) -> None:
    run = subprocess.run([sys.executable, "-m", "magstab.cli", "init", "passive", str(tmp_path / "p.toml")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "check-config" in run.stdout
    again = subprocess.run([sys.executable, "-m", "magstab.cli", "init", "passive", str(tmp_path / "p.toml")],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 2 and "exists" in again.stderr


@pytest.mark.parametrize("edit, expect", [
    (("inclination_deg = 51.6", "inclination_deg = 0.9"), "looks like radians"),
    (("attitude_deg = [10.0, 20.0, 30.0]", "attitude_deg = [0.17, 0.35, 0.52]"), "looks like radians"),
    (("inertia_kg_m2 = [0.042, 0.042, 0.0067]", "inertia_kg_m2 = [420000.0, 420000.0, 67000.0]"), "g cm^2"),
    (("gain = 1.6e5", "gain = 5e8"), "stay saturated"),
])
def test_wrong_unit_warnings(tmp_path: Path, edit, expect) -> None:
    text = STARTERS["active"]
    assert edit[0] in text
    path = tmp_path / "case.toml"
    path.write_text(text.replace(*edit))
    run = subprocess.run([sys.executable, "-m", "magstab.cli", "check-config", str(path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr  # a warning, not an error
    assert "warning:" in run.stderr and expect in run.stderr


def test_case_toml_reads_back_as_the_same_case() -> None:
    import tomllib

    from magstab.validation import passive_transients as PT
    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.cases.starter_cases import case_toml

    raw = PT.CUBESAT_1U
    back = tomllib.loads(case_toml(raw))
    assert back == raw
    assert config_from_dict(back) == config_from_dict(raw)
