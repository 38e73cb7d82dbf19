"""The Section 5 judgement and the averaged path's validation (:mod:`magstab.validation.passive_transients`)."""

from __future__ import annotations

import math

import pytest

from magstab.errors import InputError
from magstab.validation import passive_transients as PT


def test_verdict_rule():
    # within tolerance with the play rod -> confirmed
    assert PT._verdict(6.0, 1.0, {"play": 6.5, "flatley-henretty": 20.0})[0] == "confirmed"
    # both models beyond the tolerance on one side -> refuted (also when neither reached it in the run)
    assert PT._verdict(4.7, 1.0, {"play": 95.0, "flatley-henretty": 91.0})[0] == "refuted"
    assert PT._verdict(60.0, 6.0, {"play": math.inf, "flatley-henretty": math.inf})[0] == "refuted"
    # the printed value inside the models' spread -> inconclusive
    assert PT._verdict(6.0, 1.0, {"play": 3.0, "flatley-henretty": 20.0})[0] == "inconclusive"


def test_skipped_section5_names_every_printed_number():
    claims, rows = PT.section5_claims(skip="a test")
    names = {c.name for c in claims}
    assert names == {name for _, specs in PT.SECTION5 for name, *_ in specs}
    assert all(c.verdict == "inconclusive" and "a test" in c.reason for c in claims) and rows == []
    assert not any("shown, not judged" in c.reason for c in claims)


def test_averaged_case_of_the_1u_cubesat():
    cfg = PT.case_from(PT.CUBESAT_1U)
    ac = PT.averaged_case(cfg)
    assert ac.J_t == 0.002 and ac.m == 0.3
    assert [r.kappa for r in ac.rods] == [1.0, 1.0]
    assert ac.E0 > 0


def test_averaged_path_refuses_what_it_does_not_cover():
    cfg = PT.case_from("bdot-60-direct")
    with pytest.raises(InputError, match="magnet and rods"):
        PT.averaged_case(cfg)


@pytest.mark.slow
def test_averaged_against_full_on_the_slow_munin_start():
    row = PT.compare_averaged("munin-5.1-slow-play")
    # the measured errors are reported (README): here only that every path ran and is comparable
    assert row["model"] == "energy"  # a tumbling start
    for key in ("top", "energy"):
        assert math.isfinite(row[f"{key}_energy_end_error"]) and abs(row[f"{key}_energy_end_error"]) < 1.0
        assert row[f"{key}_small_parameter"]["mu_max"] < 0.1 and row[f"{key}_wall_s"] < row["wall_full_s"]


def test_cli_averaged_refuses_an_active_case(tmp_path):
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", "bdot-60-direct", "--averaged", "-o", str(tmp_path / "a")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2, res.stderr[-2000:]
    assert "magnet and rods" in res.stderr and not (tmp_path / "a").exists()


@pytest.mark.slow
def test_cli_averaged_answers_the_1u_question(tmp_path):
    import json
    import subprocess
    import sys

    case = tmp_path / "cubesat.toml"
    rods = "".join(f"""
[[rods]]
axis = {ax}
count = 1
length_m = 0.095
diameter_m = 0.001
material = "HyMu-80"
hysteresis = "play"
""" for ax in ("[0.0, 1.0, 0.0]", "[0.0, 0.0, 1.0]"))
    case.write_text(f"""name = "cubesat-1u"
[satellite]
inertia_kg_m2 = [0.002, 0.002, 0.002]
[orbit]
altitude_km = 550.0
inclination_deg = 97.59
[field]
model = "direct-dipole"
earth_dipole = "munin"
[magnet]
dipole_A_m2 = [0.3, 0.0, 0.0]
{rods}
[initial]
frame = "S"
rate_deg_s = [2.8868, 2.8868, 2.8868]
[run]
orbits = 400.0
step_s = 1.0
""")
    res = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", str(case), "--averaged", "-o", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "days" in res.stdout
    out = json.loads((tmp_path / "o" / "averaged.json").read_text())
    assert out["settling_time_h"] is not None and out["settling_time_h"] > 0


def test_averaged_path_reproduces_the_derived_cone_law():
    """Independent routes: the averaged energy equation with numerically traced Rayleigh loops
    against the registry's symbolic Theta(u) on the circular cone (munin.theta.cone)."""
    import numpy as np

    from magstab.numeric.averaged_passive import averaged_transient
    from magstab.validation.transient import cone_case, cone_laws

    tc = cone_case(15.0, epsbar=0.01, orbits=24.0)
    res = averaged_transient(PT.averaged_case(tc.config), 24 * tc.config.orbit.period_s)
    k = np.arange(1, 25)
    per = 400
    u = np.linspace(0.0, 2 * np.pi * 24, 24 * per + 1)  # the laws integrate along u from u0 = 0
    laws = cone_laws(tc, u)
    law, printed = laws["munin.theta.cone"][k * per], laws["munin.theta.cone:printed"][k * per]
    if not np.isfinite(law).all():
        pytest.skip("munin.theta.cone not derived")
    # the law's own tolerance: first order in delta_M and epsbar
    tol = tc.delta_M + tc.epsbar
    np.testing.assert_allclose(res.theta_deg[k], law, rtol=tol)
    assert np.max(np.abs(res.theta_deg[k] / printed - 1.0)) > tol  # and not the printed (16)


@pytest.mark.slow
def test_dissipation_budget_puts_the_averaged_error_in_the_fast_motion_not_the_rods() -> None:
    """The loss table, applied cycle by cycle to the rods' actual field in a full run, gives the
    full model's own rod dissipation; the averaged equation's energy decline is larger than both
    (it lets the rods see a larger amplitude than the gyroscopic motion with the axial spin does)."""
    b = PT.dissipation_budget("cubesat-1u-hymu80", orbits=4.0)
    assert abs(b["table_error"]) < 0.03, b  # the same 1 % on 8 orbits
    # the rods' work is partly paid from the spin about the magnet axis (about 2.8 deg/s)
    assert b["axial_rate_deg_s"] > 2.0 and b["full_decline_W"] < b["model_W"], b
    assert b["averaged_decline_W"] > 1.1 * b["model_W"], b


@pytest.mark.slow
def test_heavy_top_path_against_the_full_model_on_the_1u():
    """The issue's target for the 1U question (damping time within 10 % of the full model's), on
    the model `simulate --averaged` picks for it; and it is the closer of the two models there."""
    row = PT.compare_averaged("cubesat-1u-hymu80")
    assert row["model"] == "heavy-top"
    assert abs(row["top_damping_time_error"]) <= 0.10, row
    assert abs(row["top_damping_time_error"]) < abs(row["energy_damping_time_error"]), row


def _starter_cfg(**rod_changes):
    import tomllib

    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.cases.starter_cases import STARTERS

    raw = tomllib.loads(STARTERS["passive"])
    for r in raw["rods"]:
        r.update(rod_changes)
    return config_from_dict(raw)


def test_averaged_path_refuses_what_it_does_not_carry():
    from magstab.errors import InputError
    from magstab.validation.passive_transients import averaged_answer, averaged_refusal

    # the rules carried by the case itself (the measured rule: tests/validation/test_averaged_validation.py)
    assert averaged_refusal(_starter_cfg(), measured=False) is None
    why = averaged_refusal(_starter_cfg(bias_A_m=506.0))
    assert "bias_A_m" in why and "506" in why
    assert "limiting-loop" in averaged_refusal(_starter_cfg(hysteresis="limiting-loop"))
    with pytest.raises(InputError, match="does not apply"):
        averaged_answer(_starter_cfg(bias_A_m=506.0), 86400.0)


def test_cli_averaged_refuses_an_option_it_ignores(tmp_path):
    import subprocess
    import sys

    from magstab.validation.cases.starter_cases import STARTERS

    case = tmp_path / "p.toml"
    case.write_text(STARTERS["passive"])
    for extra in (["--format", "mcap"], ["--members", "4"], ["--no-compile"]):
        res = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", str(case), "--averaged", *extra,
                              "-o", str(tmp_path / "o")], capture_output=True, text=True, timeout=300)
        assert res.returncode == 2 and "not used by --averaged" in res.stderr and extra[0] in res.stderr
        assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_cli_averaged_out_writes_summary_json(tmp_path):
    import json
    import subprocess
    import sys

    from magstab.validation.averaged_rule import CASE_DIR

    # a case of the one regime the averaged path is validated in (a librating start with play rods,
    # validation/scenarios/passive-averaged/); the passive starter's regime is refused as unmeasured
    case = CASE_DIR / "1u-spherical.toml"
    res = subprocess.run([sys.executable, "-m", "magstab.cli", "simulate", str(case), "--averaged", "-o", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["kind"] == "averaged" and "settling_time_h" in s["averaged"]
