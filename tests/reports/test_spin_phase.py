"""The cone spin's phase family: derived exponents against eigenvalues, Floquet multipliers and full runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from magstab.reports import margins as mg
from magstab.reports import spin_phase as sp_


def _triaxial(rng: np.random.Generator) -> np.ndarray:
    """Principal moments of a physical body (triangle inequalities), C the largest, all distinct."""
    while True:
        A, B = np.sort(rng.uniform(0.4, 1.0, size=2))
        if A + B > 1.0 and B - A > 0.02 and B < 0.98:
            return np.diag([A, B, 1.0])


def test_first_order_exponents_are_the_small_eps_limit_of_the_eigenvalues() -> None:
    """Independent route: the eigenvalues of the linear system about each member at small eps."""
    rng = np.random.default_rng(11)
    for _ in range(4):
        case = mg.axis_cases(_triaxial(rng))[2]
        Theta = rng.uniform(0.3, 1.3)
        for eps in (1e-3, 2e-3):
            rows = sp_.linear_rows(case, Theta, eps, grid_deg=(0.0, 37.0, 90.0, 141.0))
            for r in rows:
                # five eigenvalues, three distinct first-order real parts (two pairs and one real)
                got = np.array(r.eigen)
                want = np.sort([r.first_order[0]] * 2 + [r.first_order[1]] + [r.first_order[2]] * 2)
                np.testing.assert_allclose(np.sort(got), want, rtol=0, atol=5 * eps**2)


def test_the_slowest_member_is_the_derived_worst_phase() -> None:
    """On a fine grid of phases the slowest eigen-decay sits at the derived worst phase (90 deg: B > A here) when
    the nutation exponent is the slowest; otherwise the members' slowest decay differs only at O(eps^2)."""
    rng = np.random.default_rng(5)
    grid = tuple(float(a) for a in np.arange(0.0, 180.0, 2.5))
    seen = set()
    for _ in range(8):
        case = mg.axis_cases(_triaxial(rng))[2]
        Theta, eps = rng.uniform(0.4, 1.3), rng.uniform(0.005, 0.05)
        rows = sp_.linear_rows(case, Theta, eps, grid_deg=grid)
        slow = np.array([r.slowest_eigen for r in rows])
        derived, _why = sp_.derived_worst(case, Theta, eps)
        seen.add(derived)
        if derived is None:
            assert slow.max() - slow.min() <= 20 * eps**2
        else:
            assert derived == 90.0
            assert rows[int(np.argmin(slow))].alpha0_deg == pytest.approx(90.0)
    assert seen == {None, 90.0}  # both cases occurred


def test_equal_transverse_moments_have_no_worst_member() -> None:
    rows = sp_.linear_rows(mg.axis_cases(np.diag([0.7, 0.7, 1.0]))[2], 1.2, 0.05)
    taus = [r.slowest_eigen for r in rows]
    assert max(taus) - min(taus) < 1e-9 * max(taus)
    assert sp_.derived_worst(mg.axis_cases(np.diag([0.7, 0.7, 1.0]))[2], 1.2, 0.05)[0] is None


@pytest.mark.slow
def test_full_model_decays_like_the_worst_member(measurement) -> None:
    """The preprint's case (J = 1.4, 1.6, 2.0, i = 75 deg, k = 5e5) in the cone field: for every member on the grid
    the full model's Floquet multipliers (AD of the compiled RK4 map) give linear theory's slowest time constant,
    and a full run started near the member decays at it within 5 %."""
    from magstab.validation.cases.config import load_config, scenario_paths

    cfg = load_config(scenario_paths()["bdot-polar-75-direct"])
    fam = sp_.phase_family(cfg)
    d = fam.to_dict()
    for r in d["rows"]:
        tau = r["time_constant_eigen_orbits"]
        assert r["time_constant_floquet_orbits"] == pytest.approx(tau, rel=1e-3), r
        assert r["time_constant_measured_orbits"] == pytest.approx(tau, rel=0.05), r
    assert d["worst_alpha0_deg"] == d["derived_worst_alpha0_deg"] == 90.0
    rows = {r["alpha0_deg"]: r for r in d["rows"]}
    measurement("spin_phase.preprint.tau_alpha0_0_orbits", rows[0.0]["time_constant_eigen_orbits"],
                "linear time constant of the member alpha0 = 0, preprint case [orbits]")
    measurement("spin_phase.preprint.tau_worst_orbits", d["worst_time_constant_orbits"],
                "linear time constant of the worst member (alpha0 = 90 deg), preprint case [orbits]")
    measurement("spin_phase.preprint.tau_worst_measured_orbits", rows[90.0]["time_constant_measured_orbits"],
                "full cone-field run near the member alpha0 = 90 deg: measured time constant [orbits]")
    measurement("spin_phase.preprint.tau_worst_first_order_orbits", rows[90.0]["time_constant_first_order_orbits"],
                "first-order time constant of the member alpha0 = 90 deg [orbits]")
    worst_dev = max(abs(r["time_constant_measured_orbits"] / r["time_constant_eigen_orbits"] - 1) for r in d["rows"])
    measurement("spin_phase.preprint.measured_max_rel_dev", worst_dev,
                "largest relative deviation of a measured member time constant from linear theory")
    floq_dev = max(abs(r["time_constant_floquet_orbits"] / r["time_constant_eigen_orbits"] - 1) for r in d["rows"])
    measurement("spin_phase.preprint.floquet_max_rel_dev", floq_dev,
                "largest relative deviation of a member's full-model Floquet time constant from linear theory")
    assert math.isfinite(worst_dev) and math.isfinite(floq_dev)


def test_modules_documented(assert_module_documented) -> None:
    for mod in ("magstab.reports.spin_phase", "magstab.reports.spin_phase_section"):
        assert_module_documented(mod)
