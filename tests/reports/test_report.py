"""`magstab report` end to end on an active case: files, numbers, plain problems at the top."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from magstab.validation.cases.config import scenario_paths

# the preprint's case with two equal largest moments: no unique max-inertia axis
_BASE = scenario_paths()["bdot-polar-75-direct"].read_text()
assert "inertia_kg_m2 = [1.4, 1.6, 2.0]" in _BASE
DEGENERATE = _BASE.replace("inertia_kg_m2 = [1.4, 1.6, 2.0]", "inertia_kg_m2 = [1.4, 2.0, 2.0]").replace(
    'name = "bdot-polar-75-direct"', 'name = "bdot-degenerate"'
)


def _report(config: str, out: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "magstab.cli", "report", config, "--out", str(out)],
        capture_output=True, text=True, timeout=900,
    )


@pytest.fixture(scope="module")
def preprint_report(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rep") / "bdot75"
    run = _report("bdot-polar-75-direct", out)
    assert run.returncode == 0, run.stderr
    return out


def test_files_and_self_contained_html(preprint_report: Path) -> None:
    names = {p.name for p in preprint_report.iterdir()}
    assert {"report.html", "report.md", "margins.json"} <= names
    page = (preprint_report / "report.html").read_text()
    assert not re.search(r"(src|href)=['\"]https?:", page)
    assert page.count("data:image/png;base64,") >= 2
    for heading in ("Final spin axis and its stability", "Distance to the stability boundary",
                    "Exponents against the gain", "Gain design from full simulations of this satellite",
                    "Periodic final motion", "Worst spin phase of the final spin (cone model)"):
        assert heading in page


def test_margins_numbers(preprint_report: Path) -> None:
    m = json.loads((preprint_report / "margins.json").read_text())
    axes = m["axes"]
    assert [a["stable"] for a in axes] == [False, False, True]
    mx = axes[2]
    # python-control poles and the roots of the compiled characteristic polynomial agree
    np.testing.assert_allclose(np.array(mx["poles"]), np.array(mx["poly_roots"]), atol=1e-8)
    assert all(d > 0 for d in mx["hurwitz_determinants"])
    assert m["problems"] == []
    fm = m["final_motion"]
    assert fm["phase_index"] is not None  # the neutral phase of the quasi-periodic final motion
    assert 0 < fm["margin"] < 1
    # the full-model contraction rates sit near the cone model's exp(2 pi Re lam) (first order in eps)
    rest = sorted(v for k, v in enumerate(fm["multipliers_per_orbit"])
                  if k not in (fm["phase_index"], fm["normalisation_index"]))
    np.testing.assert_allclose(rest, sorted(fm["cone_model_multipliers"]), atol=0.08)
    avg = m["predictions"]["bdot.averaged.spin_vector (this field model)"]
    assert 1.7 < avg["spin_rate_orbital"][0] < 1.9
    # the margin quotes the worst member of the cone spin's phase family, checked by the full model
    fam = m["spin_phase"]
    assert fam["worst_alpha0_deg"] == fam["derived_worst_alpha0_deg"] == 90.0
    taus = [r["time_constant_eigen_orbits"] for r in fam["rows"]]
    assert fam["worst_time_constant_orbits"] == max(taus) > taus[0]
    for r in fam["rows"]:
        assert r["time_constant_floquet_orbits"] == pytest.approx(r["time_constant_eigen_orbits"], rel=1e-3)
        assert r["time_constant_measured_orbits"] == pytest.approx(r["time_constant_eigen_orbits"], rel=0.05)


@pytest.mark.slow
def test_degenerate_inertia_is_reported_plainly(tmp_path: Path) -> None:
    """Two equal largest moments: the max-axis spin is neutral (not a stable/unstable pick from
    rounding), no "best gain" is picked from noise, and the report says what that means."""
    cfg = tmp_path / "degenerate.toml"
    cfg.write_text(DEGENERATE)
    run = _report(str(cfg), tmp_path / "out")
    assert run.returncode == 0, run.stderr
    m = json.loads((tmp_path / "out" / "margins.json").read_text())
    assert m["inertia_shape"] == "prolate"
    assert m["axes"][2]["verdict"] == "neutral"
    assert not any("NOT asymptotically stable" in p for p in m["problems"])
    assert m["gain"]["best_eps"] == "nan"  # undefined, written as such
    md = (tmp_path / "out" / "report.md").read_text()
    assert "neutral exponent" in md and "Best gain: undefined" in md


def test_the_first_screen_is_the_answer(preprint_report: Path) -> None:
    """The user's numbers (detumble time and its criterion, final rate in deg/s, pointing, the
    torquers) come first, then the warnings, then the analysis."""
    md = (preprint_report / "report.md").read_text()
    headings = re.findall(r"^## (.+)$", md, flags=re.M)
    assert headings[0] == "Answers from the full simulation"
    first = md.split("\n## ")[1]
    for row in ("detumble time (\\|omega\\| stays below", "deg/s = ", "spin axis to orbit normal", "torquers",
                "Recommended gain (full simulations"):
        assert row in first, row
    assert md.index("## Answers from the full simulation") < md.index("No physical inconsistency") < md.index("## Satellite")
