"""The magnetometer-noise prediction (validation/noise_spin.py): premises refused with their numbers,
and ensembles of full runs against the first-order derivation (symbolic/sampled_noise.py)."""

from __future__ import annotations

import numpy as np
import pytest

from magstab.numeric.torques import BDotNormalized, BDotSign
from magstab.validation import noise_spin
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
    assert p.jitter_rms_deg_s > 0 and p.increment_rms_deg_s > p.jitter_rms_deg_s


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
def test_ensembles_of_full_runs_against_the_first_order_theory() -> None:
    """8 seeds per level, 1.5 orbits, the last orbit at the sample instants.  The sample-to-sample rate
    change is what the first-order theory predicts exactly (increments and their -1/2 correlation); the
    noiseless runs are far from it; the mean |w|^2 rise is NOT the first-order value (the unbraked spin
    about the field line), which is why the report gives no mean rate."""
    levels = (noise_spin.Level(0.0), noise_spin.Level(0.5), noise_spin.Level(0.5, lsb_uT=0.5), noise_spin.Level(2.0))
    rows = noise_spin.ensemble_check(levels, members=8, orbits=1.5)
    clean, mid, quant, big = rows
    pm = mid["prediction"]
    assert pm["applies"]
    # first order: the rate change per sample within 3 % (the effect itself is the whole number)
    assert mid["increment_rms_deg_s"] == pytest.approx(pm["increment_rms_deg_s"], rel=0.03)
    assert mid["increment_correlation"] == pytest.approx(pm["increment_correlation"], abs=0.02)
    # quantisation adds lsb^2/12 to the noise variance (4 % in the increments here)
    pq = quant["prediction"]
    assert quant["increment_rms_deg_s"] == pytest.approx(pq["increment_rms_deg_s"], rel=0.015)
    assert pq["increment_rms_deg_s"] > 1.03 * pm["increment_rms_deg_s"]
    # the noiseless ensemble does not match the noisy prediction
    assert clean["increment_rms_deg_s"] < 0.05 * pm["increment_rms_deg_s"]
    assert clean["increment_correlation"] > 0.9
    # the mean rate's rise is not first order: at 2 uT it is more than 10x the jitter's power
    pb = big["prediction"]
    assert big["mean_square_rise_deg2_s2"] > 10 * np.degrees(np.degrees(pb["mean_square_rise_rad2_s2"]))
    assert big["field_line_spin_rms_deg_s"] > 5 * mid["field_line_spin_rms_deg_s"]


@pytest.mark.parametrize("modname", ["magstab.validation.noise_spin", "magstab.symbolic.sampled_noise"])
def test_every_parameter_of_a_public_function_is_documented(modname, assert_module_documented) -> None:
    assert_module_documented(modname)
