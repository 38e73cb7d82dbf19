"""Gain design from full simulations: the detumble time of the user's own case against the gain."""

from __future__ import annotations

import numpy as np

from magstab.validation.gain_design import gain_design
from magstab.validation.cases.config import load_config
from magstab.validation.cases.starter_cases import write_starter


def test_a_3u_with_saturating_torquers_has_an_interior_optimum(tmp_path) -> None:
    """Too small a gain damps slowly; too large a one keeps the saturated torquers switching
    (bang-bang, dipole no longer along -dB/dt): the detumble time is U-shaped in the gain."""
    cfg = load_config(write_starter("active", tmp_path / "a.toml"))
    g = gain_design(cfg, factors=np.array([1 / 30, 1.0, 30.0]), orbits=8.0)
    low, mid, high = (r["detumble_time_h"] for r in g["rows"])
    assert None not in (low, mid, high)
    assert mid < low and mid < high
    rec = g["recommended"]
    assert rec["k_min"] <= cfg.control.gain <= rec["k_max"] and "within 10 %" in rec["criterion"]
    assert 1.7 < g["rows"][1]["final_rate_omega0"] < 2.3  # settled at the case's gain: the ~2 omega0 final spin


def test_bcross_runs_the_published_rule_on_the_same_batch() -> None:
    import math

    from magstab.validation.gain_rules import avanzini_giulietti_gain

    cfg = load_config("cubesat-3u-bcross")
    g = gain_design(cfg, factors=np.array([1.0, 5.0]), orbits=4.0)
    assert g["gain_name"] == "k_bcross" and g["gain_unit"] == "N m s"
    pub = g["published_rule"]
    rule = avanzini_giulietti_gain(cfg)
    assert [r["gain"] for r in pub["rows"]] == sorted({rule["k_min"], rule["k_max"]})
    # the verdict follows from the runs: the rule's slowest detumble against the best of all runs
    times = [r["detumble_time_h"] for r in g["rows"] + pub["rows"] if r["detumble_time_h"] is not None]
    worst_rule = [r["detumble_time_h"] for r in pub["rows"]]
    if None in worst_rule:
        assert pub["verdict"] == "refuted"
    else:
        ratio = max(worst_rule) / min(times)
        assert math.isclose(pub["time_ratio_to_best"], ratio)
        assert pub["verdict"] == ("confirmed" if ratio <= 1.1 else "refuted")


def test_a_law_without_a_gain_is_refused() -> None:
    import pytest

    from magstab.errors import InputError

    with pytest.raises(InputError, match="no gain to design"):
        gain_design(load_config("cubesat-3u-bdot-sign"))


def test_the_grid_is_the_satellites_own() -> None:
    """The grid is GRID_EPS x k_ref, whatever gain the file holds (k_ref: eps_direct = 1)."""
    import pytest

    import magstab
    from pathlib import Path

    from magstab.validation.gain_design import GRID_EPS, reference_gain

    case = magstab.load(Path(__file__).resolve().parents[2] / "examples" / "cubesat-6u-sso.toml")
    k_ref, _ = reference_gain(case.config)
    assert reference_gain(case.with_values({"control.gain": 9e5}).config)[0] == k_ref
    assert case.config.derived()["eps_direct"] * k_ref / case.config.control.gain == pytest.approx(1.0, rel=1e-12)
    g = gain_design(case.with_values({"control.gain": 9e5}).config, orbits=1.0)
    np.testing.assert_allclose([r["gain"] for r in g["rows"]], k_ref * GRID_EPS)


@__import__("pytest").mark.slow
def test_the_grid_and_the_recommendation_do_not_depend_on_the_files_gain() -> None:
    """The same 6U from three starting gains: one grid (the satellite's k_ref), one range."""
    import math
    from pathlib import Path

    import magstab
    from magstab.validation.gain_design import GRID_EPS, POINTING_MARGIN_DEG, reference_gain

    case = magstab.load(Path(__file__).resolve().parents[2] / "examples" / "cubesat-6u-sso.toml")
    cfg = case.config
    k_ref, _ = reference_gain(cfg)
    # k_ref from its definition, computed here from the case's numbers: eps_direct(k_ref) = 1
    assert cfg.derived()["eps_direct"] * k_ref / cfg.control.gain == __import__("pytest").approx(1.0, rel=1e-12)
    out = [gain_design(case.with_values({"control.gain": k}).config, orbits=6.0) for k in (2e4, 3.2e5)]
    assert [r["gain"] for r in out[0]["rows"]] == [r["gain"] for r in out[1]["rows"]]
    np.testing.assert_allclose([r["gain"] for r in out[0]["rows"]], k_ref * GRID_EPS)
    assert out[0]["recommended"] == out[1]["recommended"]
    rec = out[0]["recommended"]
    assert rec["k_min"] < rec["k_max"]  # a range, its ends interpolated between grid points
    rows = out[0]["rows"]
    done = [r for r in rows if r["detumble_time_h"] is not None]
    best = min(r["detumble_time_h"] for r in done)
    best_point = min(r["final_spin_axis_to_orbit_normal_deg"] for r in done)
    for r in rows:
        if r["gain"] in rec["grid_points"]:
            assert r["detumble_time_h"] <= 1.1 * best
            assert r["final_spin_axis_to_orbit_normal_deg"] <= best_point + POINTING_MARGIN_DEG
    assert not rec["at_grid_edge"] and out[0]["best_at_grid_edge"] is False
    assert all(math.isfinite(r["gain"]) for r in rows)


def test_a_range_at_the_end_of_the_grid_is_flagged(tmp_path) -> None:
    cfg = load_config(write_starter("active", tmp_path / "a.toml"))
    g = gain_design(cfg, factors=np.array([1 / 30, 1 / 10, 1 / 3]), orbits=6.0)  # every gain too small
    times = [r["detumble_time_h"] for r in g["rows"]]
    if all(t is not None for t in times) and times[-1] == min(times):
        assert g["best_at_grid_edge"] is True
        assert g["recommended"] is None or g["recommended"]["at_grid_edge"] is True


def test_a_case_that_starts_below_the_criterion_is_designed_by_pointing_and_gets_no_rule_verdict() -> None:
    """Every gain 'detumbles' at t = 0 when the start is already below the threshold: the design compares the
    gains by their final pointing and says so, and the rule's verdict does not apply (it divided by the zero
    best time: ZeroDivisionError)."""
    import magstab

    case = magstab.load("cubesat-3u-bcross").with_values({"initial.rate_deg_s": [0.01, -0.01, 0.01]})
    g = gain_design(case.config, factors=np.array([1.0, 5.0]), orbits=1.0)
    assert all(r["detumble_time_h"] == 0.0 for r in g["rows"])
    rec = g["recommended"]  # compared by the final pointing alone, and it says so
    assert rec is not None and "starts below 0.5 deg/s, so no detumble time to compare" in rec["criterion"]
    assert g["published_rule"]["verdict"] == "does not apply" and g["best_at_grid_edge"] is None
