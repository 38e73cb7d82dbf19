"""The magnetometer-noise prediction (validation/noise_spin.py): premises refused with their numbers,
and ensembles of full runs against the first-order derivation (symbolic/sampled_noise.py)."""

from __future__ import annotations

import numpy as np
import pytest

from magstab.numeric.torques import BDotNormalized, BDotSign
from magstab.validation import noise_spin, noise_spin_check
from magstab.validation.cases.config import load_config, scenario_paths

B_WINDOW = np.linspace(24e-6, 47e-6, 40)


def _predict(**over):
    args = dict(law=BDotNormalized, gain=4.4e-6, moments_kg_m2=(1e-3, 1e-3, 1e-3), period_s=0.25, duty=0.6,
                noise_rms_T=(5e-7,) * 3, lsb_T=0.0, B_abs_T=B_WINDOW)
    args.update(over)
    return noise_spin.predict(**args)


def test_within_its_premises_it_predicts() -> None:
    p = _predict()
    assert p.applies and p.reasons == ()
    assert p.increment_correlation == pytest.approx(-0.5, abs=1e-3)
    # the normalised law has the second-order kicks; -Bdot (linear in the reading) has none
    assert p.second_order_square_rise_rad2_s2 > 0 and p.mean_rate_rise_deg_s is None
    from magstab.numeric.torques import BDot

    q = _predict(law=BDot, gain=7800.0, rate_rad_s=np.full(B_WINDOW.shape, 2.2e-3))
    assert q.applies and q.second_order_square_rise_rad2_s2 is None and q.mean_rate_rise_deg_s > 0


@pytest.mark.parametrize("over,match", [
    (dict(law=BDotSign, gain=0.02), "no first-order response"),
    (dict(noise_rms_T=(5e-7, 5e-7, 8e-7)), "not isotropic"),
    (dict(lsb_T=2e-6), "quantisation not dithered"),
    (dict(moments_kg_m2=(1e-3, 1e-3, 2e-3)), "not nearly isotropic"),
    (dict(noise_rms_T=(4e-6,) * 3), "noise not small"),
    (dict(gain=1e-3), "relaxation per sample"),
    (dict(max_dipole_A_m2=0.02), "saturates the torquers"),
    (dict(own_magnetometer_period=True), "sample period of its own"),
])
def test_outside_its_premises_it_gives_no_number(over, match) -> None:
    p = _predict(**over)
    assert not p.applies and p.jitter_rms_deg_s is None and p.mean_square_rise_rad2_s2 is None
    assert any(match in r for r in p.reasons), p.reasons


def test_the_shipped_noisy_1u_is_outside_the_premises_its_noise_saturates_the_torquers() -> None:
    cfg = load_config(scenario_paths()["cubesat-1u-bdot-normalized-noisy"])
    p = noise_spin.predict_for_case(cfg, B_WINDOW)
    assert p is not None and not p.applies
    assert any("saturates" in r for r in p.reasons), p.reasons


@pytest.mark.slow
def test_ensembles_of_full_runs_against_the_derivation() -> None:
    """8 seeds per level, 1.5 orbits, the last orbit at the sample instants (about 10 s).

    - the sample-to-sample rate change is the first-order theory's (increments and their -1/2
      correlation), quantisation adding lsb^2/12;
    - the mean square deviation from the noiseless run across the field line is first + second order,
      and the second order is most of it at 0.5 uT (the first-order value alone is refuted);
    - the noiseless ensemble is far from the noisy prediction;
    - -Bdot (linear in the reading): the mean rate's rise is predicted.
    """
    levels = (noise_spin_check.Level(0.0), noise_spin_check.Level(0.5), noise_spin_check.Level(0.5, lsb_uT=0.5))
    clean, mid, quant = noise_spin_check.ensemble_check(levels, members=8, orbits=1.5)
    pm, pq = mid["prediction"], quant["prediction"]
    assert pm["applies"] and pq["applies"]
    assert mid["increment_rms_deg_s"] == pytest.approx(pm["increment_rms_deg_s"], rel=0.03)
    assert mid["increment_correlation"] == pytest.approx(pm["increment_correlation"], abs=0.02)
    assert quant["increment_rms_deg_s"] == pytest.approx(pq["increment_rms_deg_s"], rel=0.015)
    assert pq["increment_rms_deg_s"] > 1.03 * pm["increment_rms_deg_s"]  # the lsb's part is resolved
    both = np.degrees(np.degrees(pm["mean_square_rise_rad2_s2"] + pm["second_order_square_rise_rad2_s2"]))
    first = np.degrees(np.degrees(pm["mean_square_rise_rad2_s2"]))
    assert mid["braked_square_rise_deg2_s2"] == pytest.approx(both, rel=0.2)
    assert mid["braked_square_rise_deg2_s2"] > 2.5 * first
    assert clean["increment_rms_deg_s"] < 0.05 * pm["increment_rms_deg_s"]
    assert clean["increment_correlation"] > 0.9 and clean["braked_square_rise_deg2_s2"] == 0.0
    b_clean, b_mid = noise_spin_check.ensemble_check((noise_spin_check.Level(0.0), noise_spin_check.Level(2.0)), members=8, orbits=1.5,
                                               law=noise_spin_check.BDOT_CHECK)
    pb = b_mid["prediction"]
    assert b_mid["mean_rate_rise_deg_s"] == pytest.approx(pb["mean_rate_rise_deg_s"], rel=0.1)
    assert b_mid["braked_square_rise_deg2_s2"] == pytest.approx(np.degrees(np.degrees(pb["mean_square_rise_rad2_s2"])),
                                                                rel=0.1)


@pytest.mark.parametrize("modname", ["magstab.validation.noise_spin", "magstab.validation.noise_spin_check",
                                     "magstab.symbolic.sampled_noise"])
def test_every_parameter_of_a_public_function_is_documented(modname, assert_module_documented) -> None:
    assert_module_documented(modname)


ISO_CASE = """
name = "iso-noise"
[satellite]
inertia_kg_m2 = [0.001, 0.001, 0.001]
[orbit]
altitude_km = 500.0
inclination_deg = 90.0
[field]
model = "direct-dipole"
[control]
law = "bdot-normalized"
sample_period_s = 0.25
duty_cycle = 0.6
[magnetometer]
noise_rms_uT = [0.5, 0.5, 0.5]
seed = 3
[initial]
rate_deg_s = [3.0, -2.0, 4.0]
[run]
orbits = 2.5
step_s = 0.25
[analysis]
window_orbits = [1.5, 2.5]
"""


def test_a_noisy_case_summary_and_report_give_the_prediction_beside_the_measurement(tmp_path) -> None:
    from magstab.reports.control_law import answers_section
    from magstab.validation.runs.simulate import simulate_case

    case = tmp_path / "iso.toml"
    case.write_text(ISO_CASE)
    res = simulate_case(load_config(case), tmp_path / "out", formats=(), auto_predictions=False)
    ns = res.summary["answers"]["noise_spin"]
    p = ns["prediction"]
    assert p["applies"], p["reasons"]
    assert ns["measured_increment_rms_deg_s"] == pytest.approx(p["increment_rms_deg_s"], rel=0.03)
    sec = answers_section(tmp_path / "out" / "summary.json")
    text = repr(sec.__dict__)
    assert "rate change per control period" in text and "not predicted" in text


def test_a_run_still_detumbling_gets_no_prediction(tmp_path) -> None:
    from magstab.validation.runs.simulate import simulate_case

    case = tmp_path / "iso.toml"
    case.write_text(ISO_CASE.replace("rate_deg_s = [3.0, -2.0, 4.0]", "rate_deg_s = [60.0, -40.0, 80.0]")
                    .replace("orbits = 2.5", "orbits = 0.3").replace("window_orbits = [1.5, 2.5]", "window_orbits = [0.0, 0.3]"))
    res = simulate_case(load_config(case), tmp_path / "out", formats=(), auto_predictions=False)
    p = res.summary["answers"]["noise_spin"]["prediction"]
    assert not p["applies"] and p["jitter_rms_deg_s"] is None
    assert any("not in the steady state" in r for r in p["reasons"])
