"""Predictions and verdicts: each checked by a route independent of the code under test."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from magstab.validation.claims import judge, settling
from magstab.validation.cases.config import load_config
from magstab.validation.predictions import (
    Prediction,
    averaged_spin_for,
    predictions_for,
    registry_value,
    small_parameters,
)


def _has(name: str) -> bool:
    from magstab.symbolic import registry

    try:
        registry.load(name)
        return True
    except (FileNotFoundError, KeyError):
        return False


# --------------------------------------------------------------------------------------------
# registry evaluation


@pytest.mark.skipif(not _has("bdot.spin_rate.near_polar"), reason="bdot.spin_rate.near_polar not committed yet")
def test_periodic_result_is_averaged_over_u_like_sympy_integrates_it() -> None:
    from magstab.symbolic import registry

    expr = registry.load("bdot.spin_rate.near_polar")
    u = next(s for s in expr.free_symbols if s.name == "u")
    eps = next(s for s in expr.free_symbols if s.name == "eps")
    exact = float(sp.integrate(expr.subs(eps, 0.11), (u, 0, 2 * sp.pi)) / (2 * sp.pi))
    value, why = registry_value("bdot.spin_rate.near_polar", {"eps": 0.11})
    assert why == "" and value == pytest.approx(exact, rel=1e-12)


@pytest.mark.skipif(not _has("bdot.spin_rate.near_polar.F"), reason="not committed")
def test_secular_dependence_on_u_is_refused() -> None:
    value, why = registry_value("bdot.spin_rate.near_polar.F", {"eps": 0.11})
    assert value is None and "not 2 pi-periodic" in why


def test_missing_results_are_reported_not_faked() -> None:
    value, why = registry_value("bdot.no_such_result", {})
    assert value is None and why.startswith("result not derived")
    value, why = registry_value("nogroup.x", {})
    assert value is None and why.startswith("result not derived")


@pytest.mark.skipif(not _has("bdot.stable_axis"), reason="bdot.stable_axis not committed yet")
def test_stable_axis_condition_is_true_only_for_the_largest_moment() -> None:
    A, B, C = 1.4, 1.6, 2.0
    for spin, others, expected in ((C, (A, B), True), (B, (A, C), False), (A, (B, C), False)):
        a, b = others
        bind = {"lambda_A": (b - spin) / a, "lambda_B": (spin - a) / b}
        value, _ = registry_value("bdot.stable_axis", bind)
        assert value is expected


# --------------------------------------------------------------------------------------------
# magstab's averaged prediction


def test_averaged_spin_at_the_pole_is_nine_fifths_by_exact_quadrature() -> None:
    """Independent route: the averages of the direct dipole at i = pi/2 by sympy, solved by hand.

    In S, B ~ (cos u * 3 sin u ... ) -- here from the symbolic field model and exact integrals."""
    from magstab.symbolic.bdot_averaged import averaged_spin_vector
    from magstab.symbolic.fields import direct_dipole_S
    from magstab.symbolic.symbols import i, u

    w = averaged_spin_vector(sp.Matrix(direct_dipole_S(u, i, 1)).subs(i, sp.pi / 2))
    exact = float(sp.sqrt(w.dot(w)))
    cfg = load_config("bdot-polar-75-direct")
    import dataclasses

    cfg90 = dataclasses.replace(cfg, orbit=dataclasses.replace(cfg.orbit, inclination_deg=90.0))
    av, rotating = averaged_spin_for(cfg90)
    assert not rotating
    assert av.rate_orbital[0] == pytest.approx(exact, rel=1e-10)
    assert min(av.deviation_deg[0], 180 - av.deviation_deg[0]) == pytest.approx(0.0, abs=1e-8)


def test_rotating_field_gets_a_sliding_prediction_with_its_spread_in_the_tolerance() -> None:
    cfg = load_config("bdot-polar-75-inclined")
    preds = {p.name: p for p in predictions_for(cfg)}
    rate = preds["numeric.averaged_spin.rate"]
    assert rate.series is not None and rate.series_t_s.shape == rate.series.shape and len(rate.series) > 1
    eps = small_parameters(cfg)["eps"]
    spread = 0.5 * (rate.series.max() - rate.series.min())
    assert spread > 0
    assert rate.tolerance == pytest.approx(eps**2 * rate.value + spread, rel=1e-12)
    # the limit formulas are for the direct dipole: not claimed for this case
    assert not any(n.startswith("bdot.spin_rate.near") for n in preds)


def test_predictions_of_the_near_polar_case() -> None:
    cfg = load_config("bdot-polar-75-direct")
    preds = {p.name: p for p in predictions_for(cfg)}
    eps = cfg.derived()["eps_direct"]
    r = preds["numeric.averaged_spin.rate"]
    assert r.origin == "magstab" and r.quantity == "spin_rate_orbital" and r.statistic == "mean"
    assert r.tolerance == pytest.approx(eps**2 * r.value)
    d = preds["numeric.averaged_spin.deviation"]
    assert d.tolerance == pytest.approx(math.degrees(eps**2))
    # i = 75 deg is 15 deg from the pole, 75 deg from the equator
    assert preds["bdot.spin_rate.near_polar"].applies
    eq = preds["bdot.spin_rate.near_equatorial"]
    assert not eq.applies and eq.value is None and eq.reason.startswith("does not apply")
    p = preds["bdot.spin_rate.near_polar"]
    if p.value is not None:
        dl = math.radians(15.0)
        assert p.origin == "paper" and p.tolerance == pytest.approx((dl**2 + eps**2) * p.value)
    for q in preds.values():
        assert (q.value is None) == (q.tolerance is None) or q.name == "bdot.stable_axis"
        assert q.value is not None or q.reason


def test_eta_from_the_registry_equals_the_config_arithmetic() -> None:
    cfg = load_config("munin-5.2-final")
    preds = {p.name: p for p in predictions_for(cfg)}
    eta = preds["munin.params.eta"]
    c = judge(eta, cfg.name)
    assert c.verdict == "consistent" and c.kind == "consistency", c
    assert eta.simulation == pytest.approx(cfg.derived()["eta"], rel=1e-12)
    theta = preds["munin.theta.cone"]
    assert theta.value is None and judge(theta, cfg.name).verdict == "inconclusive"


# --------------------------------------------------------------------------------------------
# verdicts and settling


def _pred(value=1.0, tol=0.1) -> Prediction:
    return Prediction("x.y", "s", "mean", value, tol, "O(test)", "paper")


def test_verdicts() -> None:
    st = {"s": {"mean": 1.05, "min": 0.0, "max": 2.0}}
    assert judge(_pred(), "c", st, remaining_drift=0.0).verdict == "confirmed"
    assert judge(_pred(tol=0.04), "c", st, remaining_drift=0.0).verdict == "refuted"
    unsettled = judge(_pred(), "c", st, remaining_drift=0.06)
    assert unsettled.verdict == "inconclusive" and "not settled" in unsettled.reason
    assert judge(_pred(), "c", st, remaining_drift=float("inf")).verdict == "inconclusive"
    assert judge(_pred(), "c", st, remaining_drift=0.0, diverged=True).verdict == "inconclusive"
    assert judge(_pred(value=None, tol=None), "c", st).verdict == "inconclusive"
    assert judge(_pred(), "c", {"s": {"mean": float("nan")}}, shortened="short").reason == "short"


def test_weak_and_consistency_verdicts() -> None:
    st = {"s": {"mean": 1.05, "min": 0.0, "max": 2.0}}
    # tolerance 0.3 > a quarter of 1.0: within it, but weak (not counted as confirmed)
    weak = judge(_pred(tol=0.3), "c", st, remaining_drift=0.0)
    assert weak.verdict == "weak" and "not counted" in weak.reason
    # a refutation stands whatever the width
    assert judge(_pred(value=2.0, tol=0.6), "c", st, remaining_drift=0.0).verdict == "refuted"
    # a prediction of zero is measured against its scale (the alternative it must exclude)
    zero = Prediction("x.z", "s", "mean", 1.0, 0.1, "O(test)", "paper", scale=90.0)
    assert judge(zero, "c", st, remaining_drift=0.0).verdict == "confirmed"
    cons = Prediction("x.c", "v", "value", 1.0, 1e-9, "two codes", "magstab", simulation=1.0, kind="consistency")
    assert judge(cons, "c").verdict == "consistent"
    bad = Prediction("x.c", "v", "value", 1.0, 1e-9, "two codes", "magstab", simulation=1.1, kind="consistency")
    assert judge(bad, "c").verdict == "inconsistent"


def test_weaken_applies_the_rule_to_claims_built_directly() -> None:
    from magstab.validation.claims import Claim, weaken

    wide = Claim("x", "c", 4.0, 4.5, 2.0, "confirmed", "ok", "q", "s", "b", "paper")
    assert weaken(wide).verdict == "weak"
    narrow = Claim("x", "c", 4.0, 4.5, 0.9, "confirmed", "ok", "q", "s", "b", "paper")
    assert weaken(narrow).verdict == "confirmed"
    zero = Claim("x", "c", 0.0, 0.5, 6.0, "confirmed", "ok", "q", "s", "b", "paper", scale=90.0)
    assert weaken(zero).verdict == "confirmed"
    refuted = Claim("x", "c", 4.0, 9.0, 2.0, "refuted", "no", "q", "s", "b", "paper")
    assert weaken(refuted).verdict == "refuted"


def test_every_claim_names_an_existing_result() -> None:
    """Registry-named predictions of every shipped scenario exist in the committed artifacts."""
    from magstab.symbolic import registry
    from magstab.validation.cases.config import scenario_paths

    missing = []
    for name in sorted(scenario_paths()):
        for p in predictions_for(load_config(name)):
            if p.name.startswith(("numeric.", "paper.")):
                continue
            base = p.name.split(":", 1)[0]
            try:
                registry.record(base)
            except KeyError:
                missing.append((name, p.name))
            assert "result not derived" not in p.reason, (name, p.name, p.reason)
    assert not missing, missing


def test_no_confirmation_rests_on_a_tolerance_wider_than_a_quarter() -> None:
    """On the preprint's i = 60 deg case the printed near-polar deviation (13.33 deg, tolerance
    4.3 deg) can only be weak, never confirmed."""
    cfg = load_config("bdot-60-direct")
    for p in predictions_for(cfg):
        if p.value is None or p.tolerance is None:
            continue
        scale = abs(p.scale) if p.scale is not None else abs(p.value)
        st = {p.quantity: {p.statistic: p.value}}
        c = judge(p, cfg.name, st, remaining_drift=0.0)
        if p.tolerance > 0.25 * scale:
            assert c.verdict == "weak", (p.name, p.tolerance, p.value)


def test_settling_estimates_the_remaining_drift_of_a_geometric_approach() -> None:
    """x(t) = 1 - exp(-t/tau) + a sin(2 u): the distance from the window mean to the limit
    is known in closed form."""
    period, tau = 100.0, 150.0
    t = np.linspace(0, 1200.0, 120001)
    x = 1 - np.exp(-t / tau) + 0.05 * np.sin(4 * np.pi * t / period)
    window = (600.0, 1200.0)
    est = settling(t, x, window, period)
    sel = (t >= 600) & (t <= 1200)
    true = abs(1.0 - x[sel].mean())
    assert est == pytest.approx(true, rel=0.15)
    # a settled series: only the orbital oscillation, which whole-orbit thirds average out
    assert settling(t, 1 + 0.05 * np.sin(4 * np.pi * t / period), window, period) < 1e-6
    # fewer than three orbits: cannot judge
    assert settling(t, x, (600.0, 850.0), period) == float("inf")


@pytest.mark.parametrize("modname", ["magstab.validation.predictions", "magstab.validation.claims", "magstab.validation.sweeps.scan", "magstab.validation.validate"])
def test_every_parameter_of_a_public_function_is_documented(modname: str, assert_module_documented) -> None:
    assert_module_documented(modname)


# --------------------------------------------------------------------------------------------
# the Munin transient law on the circular cone (validation.transient)


def test_cone_start_puts_the_magnet_at_theta0_from_the_field() -> None:
    """The model's own output angle (not the construction) at t = 0."""
    from magstab.validation.cases.case_model import build_system, initial_state_for
    from magstab.validation.transient import cone_case

    tc = cone_case(15.0, epsbar=0.01, orbits=1.0)
    system, _, rods = build_system(tc.config)
    x0 = initial_state_for(tc.config, system, rods)
    y = dict(zip(system.output_names, np.asarray(system.outputs(0.0, x0, system.default_params)).ravel()))
    assert math.degrees(y["angle_magnet_field"]) == pytest.approx(15.0, abs=1e-9)
    # the rods' parameter as the registry defines it: H0^2 V_b alpha_R / m
    d = tc.config.derived()
    rod = tc.config.rods[0]
    v_b = rod.count * rod.volume_m3
    value, _ = registry_value("munin.params.epsbar", {"H_0": d["H0_A_m"], "V_b": v_b, "alpha_R": rod.material.rayleigh_m_A, "m": 0.3})
    if value is not None:
        assert value == pytest.approx(0.01, rel=1e-12)


def test_both_cone_laws_reduce_to_the_adiabatic_invariant_without_rods() -> None:
    """epsbar -> 0: derived and printed laws both give Theta0 (N0/N)^(1/4) -- two codes, one limit."""
    import dataclasses

    from magstab.validation.transient import cone_case, cone_laws

    tc = dataclasses.replace(cone_case(15.0, epsbar=0.01, orbits=1.0), epsbar=1e-12)
    u = np.linspace(0.0, 4 * np.pi, 2001)
    laws = cone_laws(tc, u)
    N = np.sqrt(1 + 3 * np.sin(u) ** 2)
    expected = 15.0 * N**-0.25
    assert laws["munin.theta.cone:printed"] == pytest.approx(expected, rel=1e-9)
    if np.isfinite(laws["munin.theta.cone"]).all():
        assert laws["munin.theta.cone"] == pytest.approx(expected, rel=1e-9)


@pytest.mark.slow
def test_derived_cone_law_follows_the_full_simulation(tmp_path) -> None:
    from magstab.validation.transient import compare_cone, cone_case

    # 24 orbits, as validate --full runs it: the length at which the one-natural-period window
    # used to let the precession line through (see validation.transient's docstring)
    claims, table, _ = compare_cone(tmp_path / "cone", cone_case(15.0, epsbar=0.01, orbits=24.0))
    by = {c.name: c for c in claims}
    if by["munin.theta.cone"].prediction is not None:
        assert by["munin.theta.cone"].verdict == "confirmed", by["munin.theta.cone"]
        assert by["munin.c1.cone_quadrature"].verdict == "confirmed", by["munin.c1.cone_quadrature"]
    # the comparison still discriminates: the printed exponential law is refuted on the same run
    assert by["munin.theta.cone:printed"].verdict == "refuted", by["munin.theta.cone:printed"]
    # the residual's line is the cone's precession (many cycles per orbit), not a slow drift
    assert table["residual_line"]["cycles_per_orbit"] > 5.0
