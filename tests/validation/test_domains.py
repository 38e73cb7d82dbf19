"""Every prediction has a domain: retrograde orbits through the derived mirror symmetry, and
"does not apply" (with the reason) outside a formula's small-parameter range.

Independent routes: the mirror symmetry is derived with sympy (validation.domains) and then
checked against (a) magstab's numeric orbit averaging of the *actual* retrograde field, which
uses no symmetry, and (b) full simulations at i and 180 deg - i.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest

from magstab.validation.cases.config import config_from_dict
from magstab.numeric.field import FIELD_MODELS
from magstab.validation.domains import effective_inclination_deg, mirror_symmetry
from magstab.validation.predictions import in_domain, predictions_for, small_parameters

SSO = Path(__file__).resolve().parents[2] / "examples" / "cubesat-6u-sso.toml"


def _at(inclination_deg: float, **run):
    """The 6U example at another inclination (and run length), through the case-file validator."""
    raw = tomllib.loads(SSO.read_text())
    raw["orbit"]["inclination_deg"] = inclination_deg
    raw["name"] = f"cubesat-6u-i{inclination_deg:g}"
    if "window_orbits" in run:
        raw["analysis"]["window_orbits"] = run.pop("window_orbits")
    raw["run"].update(run)
    return config_from_dict(raw)


def test_the_mirror_symmetry_is_derived(tmp_path, monkeypatch) -> None:
    from magstab.validation import domains

    checks = domains._derive_mirror_symmetry()  # sympy, not a cached answer
    assert len(checks) >= 6 and all(checks.values()), checks
    # mirror_symmetry() is that derivation, kept in the disk cache: a later process reads it back
    monkeypatch.setenv("MAGSTAB_CACHE_DIR", str(tmp_path))
    mirror_symmetry.cache_clear()
    try:
        assert mirror_symmetry() == checks
        mirror_symmetry.cache_clear()
        monkeypatch.setattr(domains, "_derive_mirror_symmetry", lambda: pytest.fail("derived again"))
        assert mirror_symmetry() == checks
    finally:
        mirror_symmetry.cache_clear()


def test_effective_inclination_only_for_a_mirror_symmetric_field() -> None:
    assert effective_inclination_deg(97.5, FIELD_MODELS["direct-dipole"].axial_dipole) == (82.5, True)
    assert effective_inclination_deg(60.0, FIELD_MODELS["direct-dipole"].axial_dipole) == (60.0, False)
    assert effective_inclination_deg(97.5, FIELD_MODELS["igrf"].axial_dipole) == (97.5, False)
    assert effective_inclination_deg(97.5, FIELD_MODELS["inclined-dipole"].axial_dipole) == (97.5, False)


def test_the_limits_are_tested_on_both_sides_of_the_pole() -> None:
    assert in_domain("bdot.deviation.near_polar", 97.5) and in_domain("bdot.deviation.near_polar", 82.5)
    assert not in_domain("bdot.deviation.near_polar", 170.0)
    assert in_domain("bdot.deviation.near_equatorial", 170.0) and not in_domain("bdot.deviation.near_equatorial", 97.5)


def test_small_parameters_are_non_negative_on_a_retrograde_orbit() -> None:
    sp_ = small_parameters(_at(97.5))
    assert sp_["delta"] == pytest.approx(math.radians(7.5)) and sp_["i"] == pytest.approx(math.radians(82.5))
    assert sp_["i_case"] == pytest.approx(math.radians(97.5))


@pytest.mark.parametrize("incl", [97.5, 120.0, 170.0])
def test_retrograde_predictions_are_the_mirror_and_never_negative(incl: float) -> None:
    retro = {p.name: p for p in predictions_for(_at(incl))}
    pro = {p.name: p for p in predictions_for(_at(180.0 - incl))}
    assert set(retro) == set(pro)
    for name, p in retro.items():
        q = pro[name]
        assert p.applies == q.applies, name
        if p.value is None:
            assert q.value is None and p.reason, name
            continue
        assert p.value >= 0.0, (name, p.value)
        if name.startswith("numeric."):
            # the numeric averaging integrates the actual retrograde field (no symmetry used)
            assert p.value == pytest.approx(q.value, rel=1e-6, abs=1e-9), name
        else:
            assert p.value == q.value, name  # the formula is evaluated at the mirror inclination
            if not name.startswith("bdot.stable_axis"):
                assert "mirror inclination" in p.reason, name


def test_outside_its_domain_a_formula_says_does_not_apply() -> None:
    preds = {p.name: p for p in predictions_for(_at(130.0))}
    for name in ("bdot.deviation.near_polar", "bdot.spin_rate.near_equatorial"):
        p = preds[name]
        assert not p.applies and p.value is None and p.reason.startswith("does not apply")
        assert "i = 130 deg" in p.reason and "mirror inclination 50 deg" in p.reason
    # the edge of the range is inside it on both sides of the pole (60 deg and 120 deg, exactly)
    for incl in (60.0, 120.0):
        assert {p.name: p for p in predictions_for(_at(incl))}["bdot.deviation.near_polar"].applies


@pytest.mark.slow
@pytest.mark.parametrize("incl, orbits, window", [(97.5, 40.0, [25.0, 40.0]), (120.0, 40.0, [25.0, 40.0]),
                                                  (170.0, 160.0, [120.0, 160.0])])
def test_retrograde_6u_full_runs(tmp_path, incl: float, orbits: float, window: list[float]) -> None:
    """The retrograde 6U: no prediction negative, none applied outside its domain, none refuted."""
    from magstab.validation.runs.simulate import simulate_case

    res = simulate_case(_at(incl, orbits=orbits, window_orbits=window), tmp_path / "run", formats=())
    assert not res.diverged
    for c in res.verdicts:
        pred = next(p for p in res.predictions if p.name == c.name)
        if pred.value is not None:
            assert pred.value >= 0.0, (c.name, pred.value)
        assert c.verdict != "refuted", (c.name, c.verdict, c.reason)
        if c.verdict == "does not apply":
            assert pred.reason.startswith("does not apply") or "repeated" in pred.reason
    dev = res.statistics["max_axis_to_orbit_normal_deg"]["mean"]
    near_polar = next(p for p in res.predictions if p.name == "bdot.deviation.near_polar")
    if incl in (97.5, 120.0):  # within 30 deg of the pole (120 deg: at the edge)
        assert near_polar.applies and near_polar.value > 0 and abs(dev - near_polar.value) <= near_polar.tolerance
    else:
        assert not near_polar.applies


@pytest.mark.slow
def test_full_runs_at_i_and_its_mirror_settle_to_the_same_spin(tmp_path) -> None:
    """Independent of the derivation: two full simulations, 97.5 deg and 82.5 deg."""
    from magstab.validation.runs.simulate import simulate_case

    a = simulate_case(_at(97.5), tmp_path / "a", formats=()).statistics
    b = simulate_case(_at(82.5), tmp_path / "b", formats=()).statistics
    for q in ("spin_rate_orbital", "max_axis_to_orbit_normal_deg"):
        assert a[q]["mean"] == pytest.approx(b[q]["mean"], rel=2e-3), q


@pytest.mark.parametrize("incl", [97.5, 120.0, 170.0])
def test_the_other_laws_numbers_are_mirror_symmetric_too(incl: float) -> None:
    """B-cross's damping fractions and the sign law's mean |B x h| (orbit quadrature of the actual
    field, no symmetry used) are the same at i and 180 deg - i, as the derivation says."""
    import math as m

    from magstab.validation.law_predictions import cross_field_means

    a, b = cross_field_means(m.radians(incl), (0.3, -0.2, 0.9)), cross_field_means(m.radians(180.0 - incl), (-0.3, 0.2, 0.9))
    assert a == pytest.approx(b, rel=1e-12)  # the mirrored axis -Q h in S: (x, y, z) -> (-x, -y, z)
    from magstab.validation.law_predictions import bcross_numbers

    raw = tomllib.loads(SSO.read_text())
    raw["control"] = {"law": "bcross", "gain": 1e-4}
    fr = []
    for i_ in (incl, 180.0 - incl):
        raw["orbit"]["inclination_deg"] = i_
        fr.append(bcross_numbers(config_from_dict(raw))["fractions"])
    assert fr[0] == pytest.approx(fr[1], rel=1e-12)
