"""Tests of :mod:`magstab.validation.section5_ensemble` (the Munin Section 5 claims judged on ensembles)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from magstab.validation.section5_ensemble import _member_statistics, _spread, model_verdict, overall_verdict

INF = math.inf


@pytest.mark.parametrize("values, verdict, why", [
    ([50.0, 55.0, 58.0, 62.0, 70.0], "confirmed", "within the spread"),
    ([80.0, 85.0, 90.0, 95.0, 99.0], "refuted", "above"),
    ([10.0, 12.0, 15.0, 20.0, 30.0], "refuted", "below"),
    ([INF] * 5, "refuted", "above"),  # no member stops within the run: later than the print
    ([40.0, 45.0, 50.0, INF, INF], "inconclusive", "the spread runs past the run's end"),
])
def test_a_rod_models_verdict_is_the_print_against_its_spread(values, verdict, why):
    s = _spread(values)
    assert model_verdict(60.0, 6.0, s) == (verdict, why)


def test_the_overall_verdict():
    assert overall_verdict({"play": ("confirmed", "x"), "fh": ("refuted", "above")})[0] == "confirmed"
    assert overall_verdict({"play": ("refuted", "above"), "fh": ("refuted", "above")})[0] == "refuted"
    # refuted on both sides: the print lies between the models
    v, why = overall_verdict({"play": ("refuted", "above"), "ll": ("refuted", "below")})
    assert v == "inconclusive" and "play above, ll below" in why and "between the rod models" in why
    assert overall_verdict({"play": ("inconclusive", "x"), "ll": ("refuted", "below")})[0] == "inconclusive"


@pytest.mark.slow  # two models to compile (batched, and the single run's with the energy ledger)
def test_member_zero_is_the_single_run_and_its_statistics_agree():
    """Independent routes to one trajectory: the batched ensemble's member 0 against the single
    full run of passive_transients (its own integrator call, its own statistics)."""
    from magstab.validation.passive_transients import _run_statistics, case_from, full_transient
    from magstab.validation.runs.ensemble import member_series

    cfg = case_from("munin-5.2-final", name="s5-test", hysteresis="flatley-henretty", orbits=1.0, step_s=0.5)
    (t, ang, axial), = member_series(cfg, 1, sample_s=10.0)
    single = full_transient(cfg)
    assert np.allclose(t, single["t_s"]) and np.allclose(ang, single["theta_deg"], atol=1e-9)
    a, b = _member_statistics(cfg, t, ang, axial), _run_statistics(cfg, single)
    for k in a:
        assert a[k] == pytest.approx(b[k], rel=1e-9) or (math.isinf(a[k]) and math.isinf(b[k])), k


def test_member_series_refuses_a_bad_size():
    from magstab.errors import InputError
    from magstab.validation.passive_transients import case_from
    from magstab.validation.runs.ensemble import member_series

    cfg = case_from("munin-5.2-final", orbits=1.0)
    with pytest.raises(InputError, match="members = 0"):
        member_series(cfg, 0)
