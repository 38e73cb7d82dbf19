"""The shipped scenarios: every one validates, carries the papers' stated inputs, and the papers'
small numerical statements about those inputs are checked from the resolved configs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from magstab.symbolic import constants as C
from magstab.validation.cases.config import config_from_dict, scenario_paths, validate_config_file

EXPECTED = {
    "bdot-polar-75-direct",
    "bdot-polar-75-inclined",
    "bdot-60-direct",
    "bdot-60-direct-gg",
    "munin-5.1-preliminary",
    "munin-5.2-final",
    "munin-5.3-earth-rotation",
    "munin-5.4-igrf",
    "munin-planar-eta120",
    # magstab's own 3U examples of the laws of issue 12
    "cubesat-3u-bdot-sign",
    "cubesat-3u-bcross",
    "cubesat-3u-bdot-sampled",
    # issue 23: a detumbling study with a noisy magnetometer, a residual dipole and the normalised law
    "cubesat-1u-bdot-normalized-noisy",
}


def test_the_papers_cases_are_shipped() -> None:
    assert set(scenario_paths()) == EXPECTED


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_scenario_validates_and_says_what_the_paper_leaves_open(name: str) -> None:
    cfg = validate_config_file(scenario_paths()[name])
    assert cfg.name == name  # the file name is the case name
    assert cfg.source and cfg.description
    assert any("Not stated" in n or "not stated" in n for n in cfg.notes), "say which values were chosen"
    json.dumps(cfg.to_dict(), allow_nan=False)


def _cfg(name: str):
    return validate_config_file(scenario_paths()[name])


def test_preprint_section4_inputs() -> None:
    for name in ("bdot-polar-75-direct", "bdot-polar-75-inclined", "bdot-60-direct", "bdot-60-direct-gg"):
        c = _cfg(name)
        assert c.satellite.principal_moments_kg_m2 == (1.4, 1.6, 2.0)
        assert c.orbit.altitude_km == 750.0 and c.control.gain == 5e5
        assert c.initial.attitude_deg == (50.0, 50.0, 50.0) and c.initial.rate_orbital == pytest.approx((1.1, 1.1, 1.1))
        assert c.run.integrator == "rk4" and c.run.step_s == 1.0
    assert _cfg("bdot-polar-75-direct").orbit.inclination_deg == 75.0
    assert _cfg("bdot-polar-75-inclined").field.model == "inclined-dipole"
    assert not _cfg("bdot-60-direct").gravity_gradient and _cfg("bdot-60-direct-gg").gravity_gradient


def test_preprint_epsilon_is_the_printed_0_11() -> None:
    """'Control gain 5e5 (approximately eps ~ 0.11)': the Section 3 definition k (mu_e/r^3)^2/(C w0)."""
    d = _cfg("bdot-polar-75-direct").derived()
    # independent arithmetic from the constants
    r = C.R_EARTH + 750e3
    eps = 5e5 * (C.MU_E_PREPRINT / r**3) ** 2 / (2.0 * math.sqrt(C.GM_EARTH / r**3))
    assert d["eps_direct"] == pytest.approx(eps, rel=1e-12)
    assert round(d["eps_direct"], 2) == 0.11  # 0.1089: agrees with the print
    # the Section 2 (cone) epsilon is a different number for the same gain: never mix them
    assert d["eps_cone"] / d["eps_direct"] == pytest.approx(((1 + math.sqrt(1 + 3 * math.sin(math.radians(75)) ** 2)) / 2) ** 2)


def test_munin_field_strength_at_700_km() -> None:
    """Section 3: 'at a circular orbit with a height of 700 km [the dipole field] varies from
    18.1 A/m up to 36.2 A/m' from the equator to a pole."""
    raw = json.loads(json.dumps(_cfg("munin-planar-eta120").to_dict()))  # any Munin case
    case = {
        "name": "h700",
        "satellite": {"inertia_kg_m2": [0.046, 0.046, 0.046]},
        "orbit": {"altitude_km": 700.0, "inclination_deg": 90.0},
        "field": {"model": "direct-dipole", "earth_dipole": raw["field"]["earth_dipole"]},
        "magnet": {"dipole_A_m2": [0.3, 0.0, 0.0]},
        "initial": {},
        "run": {"orbits": 1.0, "step_s": 1.0},
    }
    h0 = config_from_dict(case).derived()["H0_A_m"]
    assert round(h0, 1) == 18.1 and round(2 * h0, 1) == 36.3  # the paper rounds 36.28 down to 36.2


def test_munin_eta_120_needs_the_smaller_final_moment() -> None:
    """'m = 0.3 A m^2 ... corresponds to eta = 120': not with the 5.1 satellite's 0.046 kg m^2."""
    c51 = _cfg("munin-5.1-preliminary")
    assert c51.magnet.dipole_A_m2 == (0.3, 0.0, 0.0)
    assert c51.derived()["eta"] == pytest.approx(131.9, abs=0.05)  # disagrees with 120 by 10%
    # eta = 120 for m = 0.3 A m^2 at 705 km needs B = mu0 m H0 / (120 w0^2)
    r = C.orbit_radius(705e3)
    b_needed = C.MU0 * 0.3 * (C.MU_M_MUNIN / (4 * math.pi * r**3)) / (120.0 * C.orbital_rate(705e3) ** 2)
    assert b_needed == pytest.approx(0.05055, abs=5e-5)
    j22_final = _cfg("munin-5.2-final").satellite.inertia_kg_m2[1][1]
    assert j22_final == 0.05053 and b_needed == pytest.approx(j22_final, rel=1e-3)


def test_munin_rates_in_deg_per_s_and_orbital_units() -> None:
    """5.1: '30 deg/s or 500 omega0' (consistent); 5.2: '10 deg/s or 175 omega0' (6% apart)."""
    w0 = C.orbital_rate(705e3)
    c51, c52 = _cfg("munin-5.1-preliminary"), _cfg("munin-5.2-final")
    assert c51.initial.rate_orbital == pytest.approx((500.0,) * 3)
    assert c52.initial.rate_orbital == pytest.approx((175.0,) * 3)
    deg51 = math.degrees(c51.initial.rate_rad_s[0])
    deg52 = math.degrees(c52.initial.rate_rad_s[0])
    assert abs(deg51 - 30.0) / 30.0 < 0.015  # 30.38 deg/s
    assert deg52 == pytest.approx(10.63, abs=0.01) and abs(deg52 - 10.0) / 10.0 > 0.05
    assert math.radians(10.0) / w0 == pytest.approx(164.6, abs=0.05)


def test_munin_rods_volume_is_the_papers_one_cubic_centimetre() -> None:
    """Section 4: 'V_rod ~ 1 cm^3 ... a pair of triples ... 15.5 cm long and 0.1 cm thick at the square cross section'."""
    for name in ("munin-5.1-preliminary", "munin-5.2-final", "munin-5.3-earth-rotation", "munin-5.4-igrf"):
        c = _cfg(name)
        assert len(c.rods) == 2 and all(r.count == 3 and r.shape == "square" for r in c.rods)
        axes = np.array([r.axis for r in c.rods])
        magnet = np.array(c.magnet.dipole_A_m2) / np.linalg.norm(c.magnet.dipole_A_m2)
        assert np.allclose(axes @ magnet, 0.0) and abs(axes[0] @ axes[1]) < 1e-15  # perpendicular planes
        assert c.derived()["rod_volume_total_m3"] == pytest.approx(0.93e-6)
        assert c.orbit.inclination_deg == 98.0
    assert _cfg("munin-5.1-preliminary").rods[0].material.coercive_A_m == 1.6  # GOST, Table 5
    assert _cfg("munin-5.2-final").rods[0].material.coercive_A_m == 0.96  # certificate, Table 3


def test_munin_final_tensor_and_field_models() -> None:
    c = _cfg("munin-5.2-final")
    j = c.satellite.inertia
    assert j[0, 0] == 0.05283 and j[0, 1] == -0.0000678 and np.allclose(j, j.T)
    assert _cfg("munin-5.3-earth-rotation").field.model == "inclined-dipole"
    igrf = _cfg("munin-5.4-igrf").field
    assert igrf.model == "igrf" and igrf.epoch == "1999-12-01"


def test_planar_periodic_case() -> None:
    c = _cfg("munin-planar-eta120")
    assert c.initial.mode == "periodic" and not c.rods
    assert c.orbit.inclination_deg == 90.0 and c.derived()["eta"] == pytest.approx(120.0)
    # the guess: the magnet (x1) along the field at u = 0, which for i = 90 deg is +S2 in (1.4)
    x1_in_S = np.array(c.initial.dcm).T @ np.array([1.0, 0.0, 0.0])
    assert np.allclose(x1_in_S, [0.0, 1.0, 0.0], atol=1e-15)


def test_munin_one_day_is_not_16_orbits_at_705_km() -> None:
    """5.3: 'a period equal to approximately 16 orbits (delta u ~ 100), which comprises one day'."""
    c = _cfg("munin-5.3-earth-rotation")
    sidereal_day = 2 * math.pi / C.OMEGA_EARTH
    orbits_per_day = sidereal_day / c.orbit.period_s
    assert orbits_per_day == pytest.approx(14.55, abs=0.01)  # not 16
    assert 2 * math.pi * orbits_per_day == pytest.approx(91.4, abs=0.1)  # delta u, not ~100
    assert 16 * c.orbit.period_s / 3600 == pytest.approx(26.33, abs=0.01)  # 16 orbits are 26.3 h
