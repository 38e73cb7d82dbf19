"""Every physical inertia tensor: the series and claims of a -Bdot run are defined from the theory,
not from an arbitrary eigenvector (a 3U has J1 = J2; a 1U cube J1 = J2 = J3)."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import pytest

from magstab.validation.cases.config import config_from_dict, scenario_paths
from magstab.validation.runs.simulate import simulate_case

BASE = tomllib.loads(scenario_paths()["bdot-60-direct"].read_text())
MAX_AXIS = ("max_axis_to_orbit_normal_deg", "deviation_deg")
FAMILIES = {
    "general": [1.4, 1.6, 2.0],
    "oblate": [1.4, 1.4, 2.0],       # unique largest moment
    "prolate": [2.0, 2.0, 1.4],      # a 3U's shape: two equal largest moments
    "spherical": [2.0, 2.0, 2.0],    # a 1U cube
    "near-degenerate": [1.4, 2.0 * (1 - 1e-4), 2.0],
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    out = {}
    root = tmp_path_factory.mktemp("inertia")
    for name, J in FAMILIES.items():
        raw = json.loads(json.dumps(BASE))
        raw["name"], raw["satellite"]["inertia_kg_m2"] = f"family-{name}", J
        out[name] = simulate_case(config_from_dict(raw), root / name, formats=("mcap",))
    return out


def _claims(res, **match):
    return [c for c in res.verdicts if all(getattr(c, k) == v for k, v in match.items())]


@pytest.mark.parametrize("name", ["prolate", "spherical"])
def test_repeated_largest_moment_has_no_max_axis_numbers(runs, name) -> None:
    res = runs[name]
    st = res.statistics
    for q in MAX_AXIS:  # undefined, not 0 or 180 from an arbitrary eigenvector
        assert st[q]["count"] == 0 and math.isnan(st[q]["mean"]), (q, st[q])
    assert "undefined" in res.summary["series"]["max_axis_to_orbit_normal_deg"]
    assert res.summary["inertia"]["largest_multiplicity"] in (2, 3)
    # nothing about the max axis is confirmed: the paper's claims and the stability of one axis
    # do not apply
    for c in res.verdicts:
        assert not (c.quantity in MAX_AXIS and c.verdict == "confirmed"), c
    (stable,) = _claims(res, name="bdot.stable_axis")
    assert stable.verdict == "does not apply" and "repeated" in stable.reason
    (paper,) = _claims(res, name="bdot.deviation.near_polar")
    assert paper.verdict == "does not apply"


@pytest.mark.parametrize("name", ["prolate", "spherical", "general", "oblate"])
def test_the_averaged_spin_vector_holds_for_every_shape(runs, name) -> None:
    """The independent route: the full simulation's spin axis and rate against magstab's averaged
    spin vector, whose derivation needs only that w is a principal axis of the largest moment."""
    res = runs[name]
    (dev,) = _claims(res, name="numeric.averaged_spin.deviation")
    (rate,) = _claims(res, name="numeric.averaged_spin.rate")
    unique = name in ("general", "oblate")
    assert dev.quantity == ("max_axis_to_orbit_normal_deg" if unique else "spin_axis_to_orbit_normal_deg")
    assert dev.verdict == "confirmed" and rate.verdict == "confirmed", (dev, rate)
    # the spin axis to the orbit normal is defined for every shape and agrees with the max axis
    # where there is one
    st = res.statistics
    assert st["spin_axis_to_orbit_normal_deg"]["mean"] == pytest.approx(dev.prediction, abs=dev.tolerance)
    if unique:
        assert st["max_axis_to_orbit_normal_deg"]["mean"] == pytest.approx(
            st["spin_axis_to_orbit_normal_deg"]["mean"], abs=0.5)
        (stable,) = _claims(res, name="bdot.stable_axis")
        assert stable.verdict == "confirmed"


def test_a_nearly_symmetric_body_is_not_judged_before_it_can_settle(runs) -> None:
    res = runs["near-degenerate"]
    # the run is defined (the max axis exists) but the spin is still far from it ...
    assert res.statistics["spin_axis_to_max_axis_deg"]["mean"] > 10.0
    # ... so no claim about the max axis gets a verdict from the transient
    for c in res.verdicts:
        if c.verdict == "does not apply":  # a limit formula outside its inclination range, never judged
            assert c.reason.startswith("does not apply"), c
            continue
        if c.quantity in (*MAX_AXIS, "spin_axis_to_max_axis_deg", "spin_rate_orbital"):
            assert c.verdict == "inconclusive" and "not settled about the max axis" in c.reason, c


def test_summary_json_names_the_shape(runs, tmp_path: Path) -> None:
    for name, res in runs.items():
        summary = json.loads((res.logs.directory / "summary.json").read_text())
        assert summary["inertia"]["shape"] == {"near-degenerate": "general"}.get(name, name)
