"""Tests of :mod:`magstab.validation.passive_long_run` (the 2U over 100 days with two rod models).

The long run's invariants are checked on the run itself, not on typed numbers: the spin about the
magnet axis changes only by the rods' axial work (the 2U is symmetric about its magnet axis, and the
magnet's torque has no axial part), the rods' material never gives energy out over a period
(passivity, in the full run), and the budget closes where the step is small against the rods' intake.
"""

from __future__ import annotations

import pytest

from magstab.validation.passive_long_run import energy_flows_markdown, long_run_markdown, long_runs


def _check_flows(f, rel=1e-3):
    for r in f["rows"]:
        span = r["to_days"] - r["from_days"]
        assert r["axial_kinetic_J"] == pytest.approx(r["rods_axial_work_J"], rel=rel, abs=1e-9 * span), r
        assert r["rods_intake_J"] >= -abs(r["residual_J"]), r  # passive within the integrator's error


def test_a_short_run_tables_its_flows():
    runs = long_runs(days=2.0, models=("flatley-henretty",))
    f = runs["flatley-henretty"]
    _check_flows(f)
    assert f["closure"]["closes"] is True
    text = energy_flows_markdown(runs)
    assert "| 0-1 |" in text and "| 1-2 |" in text and "passive" in text
    assert "| flatley-henretty |" in long_run_markdown(runs)


@pytest.mark.slow
def test_the_100_day_runs_keep_their_invariants():
    runs = long_runs()
    for model, f in runs.items():
        _check_flows(f)
        assert f["closure"]["residual_over_dissipation"] < 0.01, model  # over the whole run
        assert f["closure"]["last_day"]["residual_over_dissipation"] is not None, model
    assert runs["flatley-henretty"]["closure"]["closes"] is True
