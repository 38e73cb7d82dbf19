"""The published detumble-gain rule evaluated for a case (validation.gain_rules)."""

from __future__ import annotations

import datetime as dt
import math

import numpy as np
import pytest

from magstab.validation.cases.config import config_from_dict
from magstab.validation.gain_rules import avanzini_giulietti_gain, dipole_tilt_deg, magnetic_inclination_range_deg


def _case(field: dict, inclination: float = 51.6) -> object:
    return config_from_dict({
        "name": "ag", "satellite": {"inertia_kg_m2": [0.042, 0.042, 0.0067]},
        "orbit": {"altitude_km": 420.0, "inclination_deg": inclination}, "field": field,
        "control": {"law": "bdot", "gain": 1e4, "max_dipole_A_m2": 0.2},
        "initial": {"rate_deg_s": [10.0, 0.0, 0.0]}, "run": {"orbits": 1.0, "step_s": 1.0},
    })


def test_aligned_dipole_uses_the_orbit_inclination() -> None:
    cfg = _case({"model": "direct-dipole"})
    ag = avanzini_giulietti_gain(cfg)
    n, i = cfg.orbit.omega0_rad_s, math.radians(51.6)
    assert ag["xi_m_deg"] == (51.6, 51.6)
    assert ag["k_min"] == ag["k_max"] == pytest.approx(2 * n * (1 + math.sin(i)) * 0.0067, rel=1e-12)


def test_tilted_dipole_gives_a_range_containing_the_aligned_value() -> None:
    cfg = _case({"model": "inclined-dipole", "tilt_deg": 11.5}, inclination=97.6)
    lo, hi = magnetic_inclination_range_deg(cfg)
    assert (lo, hi) == pytest.approx((86.1, 109.1))
    ag = avanzini_giulietti_gain(cfg)
    # 90 deg lies inside the range: the largest sin is 1, the smallest is at the far end
    assert ag["sin_xi_m"] == pytest.approx((math.sin(math.radians(109.1)), 1.0))
    assert ag["k_min"] < ag["k_max"]


def test_igrf_dipole_tilt_against_the_field_itself() -> None:
    # independent route: the degree-1 IGRF field is a pure dipole, whose radial component is
    # largest on the dipole axis; find that point on a 0.25 deg grid
    from magstab.numeric.igrf import igrf_geocentric

    cfg = _case({"model": "igrf", "epoch": "2025-01-01"})
    th, ph = np.meshgrid(np.arange(0.0, 40.0, 0.25), np.arange(0.0, 360.0, 0.5), indexing="ij")
    br, _, _ = igrf_geocentric(6371.2, th, ph, dt.date(2025, 1, 1), nmax=1)
    k = np.unravel_index(np.argmax(np.abs(br)), br.shape)
    assert dipole_tilt_deg(cfg) == pytest.approx(th[k], abs=0.3)
