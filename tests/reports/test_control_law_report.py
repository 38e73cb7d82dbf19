"""The report of a case whose law the -Bdot derivations do not describe: it says which sections
do not apply, and shows the run's answers (detumble time, dipole) for every law."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from magstab.reports.control_law import answers_section, law_description
from magstab.reports.report import build_report
from magstab.validation.cases.config import load_config
from magstab.validation.document import Table


@pytest.mark.parametrize("name, words", [
    ("cubesat-3u-bdot-sign", "sign (bang-bang) -Bdot"),
    ("cubesat-3u-bcross", "B-cross"),
    ("cubesat-3u-bdot-sampled", "sampled -Bdot (T_s = 1 s, duty cycle 0.5)"),
])
def test_other_laws_say_the_bdot_sections_do_not_apply(name: str, words: str) -> None:
    cfg = load_config(name)
    assert law_description(cfg.control) == words
    doc, margins = build_report(cfg)
    assert margins["law"]["name"] == cfg.control.law
    assert any("continuous -Bdot law" in u and words in u for u in margins["unchecked"])
    titles = [getattr(b, "title", "") for b in doc.blocks]
    assert "Final spin axis and its stability" not in titles and words in doc.subtitle


def test_answers_section_from_a_summary(tmp_path: Path) -> None:
    summary = {"answers": {
        "initial_rate_deg_s": 10.0,
        "detumble": {"threshold_deg_s": 0.5, "s": 9437.0, "hours": 2.62, "orbits": 1.69, "days": 0.109},
        "final_orbit_rate_deg_s": {"mean": 0.0026, "mean_omega0": 0.04},
        "dipole": {"peak_A_m2": [0.2, 0.2, 0.2], "mean_abs_A_m2": [0.2, 0.2, 0.2], "max_dipole_A_m2": 0.2,
                   "note": "bang-bang law: each driven axis at +-max_dipole_A_m2"},
    }}
    p = tmp_path / "summary.json"
    p.write_text(json.dumps(summary))
    sec = answers_section(p)
    table = next(b for b in sec.blocks if isinstance(b, Table))
    cells = {r[0]: r[1] for r in table.rows}
    assert cells["detumble time (|w| stays below 0.5 deg/s)"] == "9437 s = 2.62 h = 1.69 orbits"
    assert "bang-bang" in cells["torquers"]
    summary["answers"]["detumble"] = {"threshold_deg_s": 0.5, "s": None, "note": "not within the run"}
    p.write_text(json.dumps(summary))
    table = next(b for b in answers_section(p).blocks if isinstance(b, Table))
    assert dict((r[0], r[1]) for r in table.rows)["detumble time (|w| stays below 0.5 deg/s)"] == "not within the run"
    assert answers_section(tmp_path / "missing.json") is None


@pytest.mark.slow
def test_report_end_to_end_on_the_bcross_scenario(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    run = subprocess.run([sys.executable, "-m", "magstab.cli", "report", "cubesat-3u-bcross", "--out", str(out)],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    md = (out / "report.md").read_text()
    assert "## Answers from the full simulation" in md and "detumble time" in md
    assert "continuous -Bdot law" in md
