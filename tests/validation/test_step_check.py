"""The step check before the run: RK4's stability limits and the laws' fastest rates.

Independent routes: the limits are checked on RK4's amplification polynomial itself; the -Bdot
and B-cross rates against the eigenvalues of the compiled model's Jacobian (casadi, the
equations of motion the run integrates), over attitudes and orbit positions.
"""

from __future__ import annotations

import math
import tomllib

import casadi as ca
import numpy as np
import pytest

from magstab.errors import InputError
from magstab.validation.cases.config import config_from_dict, load_config, scenario_paths
from magstab.validation.step_check import fastest_rates, max_field_T, rk4_limits


def _rk4_gain(z: complex) -> complex:
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


def test_rk4_limits_are_where_the_amplification_reaches_one() -> None:
    a, y = rk4_limits()
    assert abs(_rk4_gain(-a)) == pytest.approx(1.0, abs=1e-12)
    assert abs(_rk4_gain(-a * 1.001)) > 1.0 and abs(_rk4_gain(-a * 0.999)) < 1.0
    assert abs(_rk4_gain(1j * y)) == pytest.approx(1.0, abs=1e-12)
    assert abs(_rk4_gain(1j * y * 1.001)) > 1.0 and abs(_rk4_gain(1j * y * 0.999)) < 1.0


def _max_eig_over_orbit(cfg) -> float:
    """Largest |Re eig| of d(w')/dw of the case's model at w = 0, over attitudes and orbit positions."""
    from magstab.validation.cases.case_model import build_system

    system = build_system(cfg).system
    x = ca.SX.sym("x", system.nx)
    rng = np.random.default_rng(1)
    worst = 0.0
    period = cfg.orbit.period_s
    for t in np.linspace(0.0, period, 24, endpoint=False):
        jt = ca.Function("jt", [x], [ca.jacobian(system.rhs(t, x, system.default_params), x)[4:7, 4:7]])
        for _ in range(6):
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            J = np.asarray(jt(np.r_[q, 0.0, 0.0, 0.0]))
            worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(J).real))))
    return worst


@pytest.mark.parametrize("scenario", ["bdot-polar-75-direct", "cubesat-3u-bcross"])
def test_the_fastest_rate_bounds_the_model_jacobian(scenario: str) -> None:
    cfg = load_config(scenario)
    bound = fastest_rates(cfg)[0].rate_1_s
    seen = _max_eig_over_orbit(cfg)
    # the bound is reached when the field is at its largest and perpendicular to the minimum axis
    assert seen <= bound * (1 + 1e-9)
    assert seen >= 0.5 * bound


def test_max_field_of_the_direct_dipole_is_reached_on_the_orbit() -> None:
    cfg = load_config("bdot-polar-75-direct")
    i = math.radians(cfg.orbit.inclination_deg)
    u = np.linspace(0, 2 * np.pi, 2001)
    scale = cfg.field.earth_dipole_T_m3 / cfg.orbit.radius_m**3
    B = scale * np.stack([-1.5 * np.sin(2 * u) * np.sin(i), -3 * np.sin(u) ** 2 * np.sin(i) + np.sin(i),
                          np.full_like(u, np.cos(i))])
    assert np.linalg.norm(B, axis=0).max() == pytest.approx(max_field_T(cfg), rel=1e-6)


def test_every_shipped_scenario_passes_the_check() -> None:
    for name in scenario_paths():
        cfg = load_config(name)
        for r in fastest_rates(cfg):
            assert cfg.run.step_s <= r.max_step_s, (name, r)


PICO = """
name = "pico"
[satellite]
inertia_kg_m2 = [0.0015, 0.0017, 0.0018]
[orbit]
altitude_km = 500.0
inclination_deg = 97.4
[field]
model = "direct-dipole"
[control]
law = "bdot"
gain = 1e9
[initial]
frame = "S"
attitude_deg = [10.0, 10.0, 10.0]
rate_deg_s = [5.0, 5.0, 5.0]
[run]
orbits = 2.0
step_s = 1.0
"""


def test_a_gain_rk4_cannot_integrate_is_refused_with_the_largest_step() -> None:
    raw = tomllib.loads(PICO)
    with pytest.raises(InputError) as exc:
        config_from_dict(raw)
    msg = str(exc.value)
    assert "run.step_s = 1 s" in msg and "-Bdot damping" in msg and "adaptive" in msg
    h = float(msg.split("step_s <= ")[1].split(" s")[0])
    raw["run"]["step_s"] = h * 0.99
    cfg = config_from_dict(raw)  # the suggested step is accepted
    assert cfg.run.step_s * fastest_rates(cfg)[0].rate_1_s <= rk4_limits()[0]
    raw["run"]["step_s"] = 1.0
    raw["run"]["integrator"] = "adaptive"
    config_from_dict(raw)  # the adaptive integrator chooses its own step


def test_no_prediction_outside_the_small_gain_range() -> None:
    from magstab.validation.predictions import EPS_MAX, predictions_for

    raw = tomllib.loads(PICO)
    raw["run"].update(step_s=0.001, orbits=0.02)
    cfg = config_from_dict(raw)
    assert cfg.derived()["eps_direct"] > EPS_MAX
    for p in predictions_for(cfg):
        assert p.value is None and not p.applies and p.reason.startswith("does not apply"), p.name


def test_the_check_can_be_turned_off_on_purpose() -> None:
    raw = tomllib.loads(PICO)
    raw["run"]["check_step"] = False
    cfg = config_from_dict(raw)  # accepted: the user asked to watch it diverge
    assert cfg.run.check_step is False and cfg.run.step_s == 1.0
