"""``magstab sweep`` over the new laws' own keys: the B-cross gain and the sampled law's period."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

from magstab.validation.cases.config import scenario_paths


@pytest.mark.parametrize("name, vary, key", [
    ("cubesat-3u-bcross", "control.gain=[1e-5,4e-5]", "control.gain"),
    ("cubesat-3u-bdot-sampled", "control.sample_period_s=[1.0,2.0]", "control.sample_period_s"),
])
def test_sweep_over_a_law_key(tmp_path: Path, name: str, vary: str, key: str) -> None:
    text = scenario_paths()[name].read_text()
    # a short run of the shipped case (the sweep machinery, not the physics, is under test)
    text = text.replace("orbits = 6.0", "orbits = 0.2").replace("window_orbits = [4.0, 6.0]", "window_orbits = [0.1, 0.2]")
    case = tmp_path / f"{name}.toml"
    case.write_text(text)
    out = tmp_path / "sweep"
    run = subprocess.run([sys.executable, "-m", "magstab.cli", "sweep", str(case), "--vary", vary, "-o", str(out)],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert sorted(float(r[key]) for r in rows) == sorted(float(v) for v in vary.split("=")[1].strip("[]").split(","))
    assert all(r["status"] == "ok" for r in rows)
    assert all(float(r["spin_rate_orbital.mean"]) > 0 for r in rows)
