"""Full runs of the normalised -Bdot law judged against its derivation (symbolic/bdot_normalized.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from magstab.validation.cases.config import load_config

CASE = """
name = "iso-polar-bdot-normalized"
[satellite]
inertia_kg_m2 = [0.01, 0.01, 0.01]
[orbit]
altitude_km = 500.0
inclination_deg = 90.0
[field]
model = "direct-dipole"
[control]
law = "bdot-normalized"
[initial]
rate_deg_s = [3.0, -2.0, 4.0]
[run]
orbits = 4.0
step_s = 2.0
[analysis]
window_orbits = [3.0, 4.0]
"""


def _case(tmp_path: Path) -> Path:
    p = tmp_path / "iso.toml"
    p.write_text(CASE)
    return p


def test_default_gain_is_the_avanzini_giulietti_rule(tmp_path):
    from magstab.validation.gain_rules import avanzini_giulietti_gain

    cfg = load_config(_case(tmp_path))
    rule = avanzini_giulietti_gain(cfg)
    assert cfg.control.gain_from_rule
    # direct dipole: xi_m = i = 90 deg, so k = 2 n (1 + 1) J_min
    assert cfg.control.gain == pytest.approx(rule["k_min"]) == pytest.approx(4 * cfg.orbit.omega0_rad_s * 0.01)


def test_isotropic_body_on_a_polar_orbit_spins_at_the_field_lines_mean_rate(tmp_path):
    """bdot_normalized.final_rate.polar: the rate about the orbit normal tends to a motion of mean
    2 omega0 (the law brakes the rate relative to the field line, which turns twice per orbit);
    B-cross, the same law without the field line's turning, would stop the body."""
    import sympy as sp

    from magstab.symbolic import registry
    from magstab.validation.runs.simulate import simulate_case

    cfg = load_config(_case(tmp_path))
    res = simulate_case(cfg, tmp_path / "out", formats=(), auto_predictions=False)
    predicted = float(registry.load("bdot_normalized.final_rate.polar") / sp.Symbol("omega_0", positive=True))
    st = res.statistics["spin_rate_orbital"]
    assert st["mean"] == pytest.approx(predicted, rel=0.01), st
    assert res.statistics["spin_axis_to_orbit_normal_deg"]["max"] < 1.0
    a = res.summary["answers"]
    assert a["final_orbit_rate_deg_s"]["mean"] == pytest.approx(predicted * math.degrees(cfg.orbit.omega0_rad_s), rel=0.01)
