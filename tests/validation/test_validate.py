"""magstab validate: the job's outputs, verdict bookkeeping and exit status."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from magstab.validation.sweeps.scan import eps_scan, inclination_scan
from magstab.validation.validate import validate


@pytest.fixture(scope="module")
def small_job(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    res = validate(
        out, quick=True, scenarios=["bdot-polar-75-direct", "munin-5.2-final", "munin-planar-eta120"],
        run_orbits=0.05, scan_orbits=9.0, inclinations_deg=(10.0, 75.0, 90.0), eps_values=(0.11, 0.22),
        check_derivations=False, progress=lambda msg: None, pictures=True, workers=2,
    )
    return out, res


def test_summary_claims_have_the_issue_fields(small_job) -> None:
    out, res = small_job
    summary = json.loads((out / "summary.json").read_text())
    assert summary["claims"], "no claims"
    for c in summary["claims"]:
        assert {"name", "case", "prediction", "simulation", "tolerance", "verdict"} <= set(c)
        from magstab.validation.claims import VERDICTS

        assert c["verdict"] in VERDICTS
    assert summary["derive_check"]["skipped"] is True
    # every run folder has both logs
    for name in ("bdot-polar-75-direct", "munin-5.2-final"):
        assert (out / "runs" / name / "run.rrd").is_file() and (out / "runs" / name / "run.mcap").is_file()
    # the periodic-start case: runs (started on its periodic orbit) or is reported, never a crash
    assert any(c["case"] == "munin-planar-eta120" for c in summary["claims"])
    assert not any("crashed" in f for f in summary["failures"])


def test_short_runs_decide_nothing(small_job) -> None:
    """0.05-orbit runs are not settled: every claim on them is inconclusive (or, for a formula
    outside its inclination range, does not apply)."""
    out, res = small_job
    for c in res.claims:
        if c.case == "bdot-polar-75-direct" and c.statistic != "value":
            assert c.verdict in ("inconclusive", "does not apply"), c


def test_exit_status_follows_magstabs_own_claims(small_job) -> None:
    out, res = small_job
    own_refuted = [c for c in res.claims if c.origin == "magstab" and c.verdict == "refuted"]
    assert (res.exit_code == 1) == bool(own_refuted or res.failures)
    if own_refuted:
        assert all(any(c.name in f for f in res.failures) for c in own_refuted)


def test_report_has_every_claim_and_the_plots(small_job) -> None:
    out, res = small_job
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text().replace("<wbr>", "")  # long names may wrap in cells
    for c in res.claims:
        assert c.name in md and c.name in html
    assert "<img" in html and "http://" not in html.replace("http://www.w3.org", "")
    summary = json.loads((out / "summary.json").read_text())
    ran = [n for n, r in summary["runs"].items() if r.get("run")]
    assert "bdot-polar-75-direct" in ran and "munin-5.2-final" in ran
    figures = sorted(p.name for p in (out / "report_figures").iterdir())
    plots = [f for f in figures if not f.startswith("viewer_")]
    assert plots == sorted(
        [f"run_{n}.png" for n in ran if n != "munin-cone-transient"] + ["scan_inclination.png", "scan_eps.png", "transient_cone.png"]
    )
    from magstab.validation.viewer.pictures import pictures_unavailable

    if pictures_unavailable() is None:  # the real viewer's pictures beside the plots
        assert {"viewer_bdot-polar-75-direct_transient_window.png", "viewer_bdot-polar-75-direct_analysis_window.png"} <= set(figures)


def test_scan_member_equals_the_single_run_route() -> None:
    """A batched scan member and an independent single run of the same case (simulate_case,
    other code path: model outputs instead of the scan's quaternion algebra) agree."""
    import math

    from magstab.validation.cases.config import load_config
    from magstab.validation.runs.simulate import simulate_case

    scan = inclination_scan(inclinations_deg=(75.0,), orbits=6.0, dt=5.0)
    pt = scan.points[0]
    cfg = load_config("bdot-polar-75-direct")
    import dataclasses
    import tempfile

    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, step_s=5.0))
    with tempfile.TemporaryDirectory() as d:
        res = simulate_case(cfg, Path(d) / "r", orbits=6.0, formats=("mcap",), auto_predictions=False)
    for q in ("spin_rate_orbital", "max_axis_to_orbit_normal_deg"):
        # same window (3..6 orbits); the single run's statistics take every 5 s step, the scan
        # samples every 60 s: its window mean carries the sampling error of that grid (0.24 % for
        # the axis angle here; it was within 2e-3 of the single run's former 25 s samples)
        assert pt.simulation[q] == pytest.approx(res.statistics[q]["mean"], rel=4e-3), q
    assert math.isfinite(pt.remaining_drift["spin_rate_orbital"])


def test_scan_input_errors() -> None:
    from magstab.errors import InputError

    with pytest.raises(InputError, match="inclinations_deg"):
        inclination_scan(inclinations_deg=(0.0,), orbits=1.0)
    with pytest.raises(InputError, match="kind = 'passive'"):
        inclination_scan("munin-5.2-final", orbits=1.0)
    with pytest.raises(InputError, match="gravity_gradient"):
        inclination_scan("bdot-60-direct-gg", orbits=1.0)
    with pytest.raises(InputError, match="eps_values"):
        eps_scan(eps_values=(-1.0,), orbits=1.0)


def test_cli_rejects_quick_with_full(tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "magstab.cli", "validate", "--quick", "--full", "-o", str(tmp_path / "v")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and not (tmp_path / "v").exists()


@pytest.mark.slow
def test_validate_quick_cli(tmp_path: Path) -> None:
    """The whole `magstab validate --quick` (what `make demo` runs)."""
    out = tmp_path / "v"
    res = subprocess.run([sys.executable, "-m", "magstab.cli", "validate", "--quick", "-o", str(out)],
                         capture_output=True, text=True, timeout=1800)
    summary = json.loads((out / "summary.json").read_text())
    assert res.returncode == (1 if summary["failures"] else 0), res.stderr[-3000:]
    assert "[validate" in res.stderr  # progress
    names = {c["name"] for c in summary["claims"]}
    assert "numeric.averaged_spin.rate" in names
    own = [c for c in summary["claims"] if c["origin"] == "magstab" and c["verdict"] == "refuted"]
    assert not own, own


def test_derived_cone_case_is_the_base_with_the_cone_field() -> None:
    from magstab.validation.cases.config import load_config
    from magstab.validation.validate import DERIVED_CASES, derived_case

    assert "bdot-polar-75-cone" in DERIVED_CASES
    c = derived_case("bdot-polar-75-cone")
    base = load_config("bdot-polar-75-direct")
    assert c.field.model == "simplified-dipole" and c.name == "bdot-polar-75-cone"
    assert c.satellite == base.satellite and c.orbit == base.orbit and c.control == base.control
    assert c.initial == base.initial and c.run == base.run
