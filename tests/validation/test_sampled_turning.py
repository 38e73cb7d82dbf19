"""The sampled laws' next term (the field's own turning) against full runs, and the validate protocol replayed."""

from __future__ import annotations

import math

import pytest

from magstab.validation import sampled_turning as st


def test_derived_offsets_are_the_registry_numbers() -> None:
    assert st.derived_offset("bdot") == pytest.approx(1.8, abs=0)
    assert 1.8 < st.derived_offset("bdot-sign") < 2.0


def _key(law: str, duty: float) -> str:
    return f"{'sign' if law == 'bdot-sign' else 'bdot'}_d{duty:g}"


@pytest.mark.slow
@pytest.mark.parametrize("law, duty", st.SETUPS)
def test_measured_limit_is_the_turning_corrected_one(law: str, duty: float, measurement) -> None:
    """Runs a few omega0 either side of pi/((3 - d) T_s) + Omega_eff omega0; the zero of the orbit-mean braking
    (phase-averaged for the sign law) within the derivation's neglected order, omega0 T_s of Omega_eff, plus three
    standard errors of the fit."""
    m = st.fine_limit(law, duty)
    w0_Ts = math.radians(m.omega0_deg_s) * st.T_S
    tol = w0_Ts * m.derived + 3 * m.offset_se
    assert abs(m.offset - m.derived) <= tol, m
    measurement(f"sampled_bdot.turning.measured.{_key(law, duty)}", m.offset,
                f"measured largest damped rate minus pi/((3 - d) T_s), {law} d = {duty:g}, T_s = 10 s [omega0]")
    measurement(f"sampled_bdot.turning.measured_se.{_key(law, duty)}", m.offset_se,
                "standard error of that measurement [omega0]")
    if law == "bdot-sign":
        measurement(f"sampled_bdot.turning.phase_scatter.{_key(law, duty)}", m.phase_scatter,
                    "one run's scatter of the measured limit over the initial spin phase [omega0]")


@pytest.mark.slow
def test_validate_protocol_offsets_follow_from_the_derivation(measurement) -> None:
    """validate's coarse protocol (least-squares slope, six rates 0.7..1.3 w_max, linear interpolation) reported
    about +1.5 omega0 for the linear law: the derived turning-field braking put through the same protocol gives
    that number; the 9/5 is what the orbit mean's zero is."""
    from magstab.validation.law_claims import sampled_claims

    _claims, rows = sampled_claims(quick=False, progress=lambda s: None)
    limit_rows = [r for r in rows if r["rate / w_max"] == 1.0]
    for (law, duty), row in zip(st.SETUPS, limit_rows):
        text = row["damped"]
        protocol = float(text.split(",")[1].split("omega0")[0])
        replay = st.protocol_limit(law, duty)
        measurement(f"sampled_bdot.turning.validate_protocol.{_key(law, duty)}", protocol,
                    f"validate --full's largest damped rate minus pi/((3 - d) T_s), {law} d = {duty:g} [omega0]")
        measurement(f"sampled_bdot.turning.protocol_replay.{_key(law, duty)}", replay["least_squares_kernel"],
                    f"the derived turning-field braking through validate's protocol, {law} d = {duty:g} [omega0]")
        measurement(f"sampled_bdot.turning.orbit_mean_zero.{_key(law, duty)}", replay["exact_orbit_mean"],
                    f"zero of the derived turning-field orbit-mean braking, {law} d = {duty:g} [omega0]")
        if law == "bdot":
            assert protocol == pytest.approx(replay["least_squares_kernel"], abs=0.05)
        assert replay["exact_orbit_mean"] == pytest.approx(st.derived_offset(law), abs=0.02)


def test_module_documented(assert_module_documented) -> None:
    assert_module_documented("magstab.validation.sampled_turning")
