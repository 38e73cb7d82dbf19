"""The locked magnet cone along an orbit: the derived responses against the numerical following, and a full run."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from magstab.symbolic.registry import load
from magstab.validation.locked_cone import adiabatic_history

#: The 2U (docs/passive.md): moments [kg m^2], magnet [A m^2].
I_X, I_T, M = 0.004, 0.012, 0.3


def _value(name: str, **kw: float) -> float:
    expr = load(name)
    return float(expr.subs({s: kw[s.name] for s in expr.free_symbols}))


@pytest.mark.parametrize("beta_deg", [30.0, 55.0, 75.0])
def test_locked_responses_are_the_numerical_following(beta_deg: float) -> None:
    """Independent route: Newton on the steady precession and the momentum along B at |B| (1 +- h), the derivative
    by central differences, against ...locked_precession_response, ...locked_cone_response, ...locked_spin_response
    and ...locked_energy_gradient (the energy along the numerical family)."""
    u = math.cos(math.radians(beta_deg))
    B = 3e-5
    w_p = math.sqrt(M * B / ((I_T - I_X) * u))  # the s_rel = 0 member: omega_ax = omega_p u
    w_ax = w_p * u
    H_f = I_X * w_ax * u + I_T * w_p * (1 - u * u)
    h = 1e-5
    Bs = np.array([B * math.exp(-h), B, B * math.exp(h)])
    uu, wp, s = adiabatic_history(I_X, I_T, M, w_ax, H_f, Bs, u, w_p)
    assert uu[1] == pytest.approx(u, rel=1e-12) and s[1] == pytest.approx(0.0, abs=1e-12)
    kw = {"omega_p": w_p, "u_cone": u, "I_x": I_X, "I_t": I_T}
    assert (wp[2] - wp[0]) / (2 * h) == pytest.approx(_value("field_line_trap.magnet_cone.locked_precession_response",
                                                             **kw), rel=1e-6)
    assert (uu[2] - uu[0]) / (2 * h) == pytest.approx(_value("field_line_trap.magnet_cone.locked_cone_response", **kw),
                                                      rel=1e-6)
    assert (s[2] - s[0]) / (2 * h) == pytest.approx(_value("field_line_trap.magnet_cone.locked_spin_response", **kw),
                                                    rel=1e-6)
    E = 0.5 * I_X * w_ax**2 + 0.5 * I_T * wp**2 * (1 - uu**2) - M * Bs * uu
    assert (E[2] - E[0]) / (Bs[2] - Bs[0]) == pytest.approx(
        _value("field_line_trap.magnet_cone.locked_energy_gradient", m_mag=M, u_cone=u), rel=1e-6)


@pytest.mark.parametrize("beta_deg", [30.0, 55.0, 75.0])
def test_the_drain_narrows_the_cone_as_the_numerical_following_does(beta_deg: float) -> None:
    """Independent route: Newton at H_field (1 +- h), omega_ax and |B| held, against ...locked_drain_*_response; and a
    drain all the way to H_field = I_x omega_ax closes the cone (cos beta -> 1)."""
    u = math.cos(math.radians(beta_deg))
    B = 3e-5
    w_p = math.sqrt(M * B / ((I_T - I_X) * u))
    w_ax = w_p * u
    H_f = I_X * w_ax * u + I_T * w_p * (1 - u * u)
    h = 1e-6 * H_f
    out = [adiabatic_history(I_X, I_T, M, w_ax, H, np.array([B]), u, w_p) for H in (H_f - h, H_f + h)]
    kw = {"omega_p": w_p, "u_cone": u, "I_x": I_X, "I_t": I_T}
    d_wp = (out[1][1][0] - out[0][1][0]) / (2 * h)
    d_u = (out[1][0][0] - out[0][0][0]) / (2 * h)
    assert d_wp == pytest.approx(_value("field_line_trap.magnet_cone.locked_drain_precession_response", **kw), rel=1e-5)
    assert d_u == pytest.approx(_value("field_line_trap.magnet_cone.locked_drain_cone_response", **kw), rel=1e-5)
    assert d_wp > 0 > d_u
    # follow the drain in small steps towards I_x omega_ax: cos beta rises towards 1
    Hs = np.linspace(H_f, I_X * w_ax * (1 + 1e-3), 400)
    uu, wp = u, w_p
    for H in Hs:
        uu_a, wp_a, _ = adiabatic_history(I_X, I_T, M, w_ax, float(H), np.array([B]), uu, wp)
        uu, wp = float(uu_a[0]), float(wp_a[0])
    assert uu > 0.99


def test_turning_lock_is_where_the_offset_reaches_a_right_angle() -> None:
    kw = {"H_field": 4e-4, "m_mag": M, "u_cone": 0.6, "B_mag": 2.5e-5}
    lock = _value("field_line_trap.magnet_cone.turning_lock", **kw)
    assert _value("field_line_trap.magnet_cone.turning_offset", Omega_b=lock, **kw) == pytest.approx(1.0)
    # the rod amplitude at the precession rate is |B| sin(eps) |e_perp| / mu0, |e_perp| 1 at psi_rod = 90 deg
    amp = load("field_line_trap.magnet_cone.turning_rod_amplitude")
    sub = {s: v for s, v in ((s, {**kw, "Omega_b": 0.5 * lock, "psi_rod": math.pi / 2,
                                  "mu_0": 4e-7 * math.pi}[s.name]) for s in amp.free_symbols)}
    assert float(amp.subs(sub)) == pytest.approx(2.5e-5 * 0.5 / (4e-7 * math.pi))


def test_locked_cone_run_refuses_a_cone_that_cannot_follow_the_field() -> None:
    """At 8 deg/s the 2U's cone is so wide (cos beta ~ 0.04) that the magnet cannot turn its momentum with the field
    line (...turning_lock): no locked cone, and the run refuses rather than report one."""
    from magstab.validation.locked_cone import locked_cone_run

    with pytest.raises(ValueError, match="above what the cone follows"):
        locked_cone_run("flatley-henretty", rate_deg_s=8.0, orbits=2)


@pytest.mark.slow
def test_locked_cone_rods_intake_against_the_derived_loss(measurement) -> None:
    """Full runs of the 2U started on the locked cone (6 orbits, RK4 1 s) against the derived history.

    Tolerance fixed before the 6-orbit comparison was first run (after a 3-orbit preview, reported in
    docs/findings-derived.md): the rods' intake per orbit over orbits 2-6 (least-squares slope of the ledger's
    ``int B.dm``) within 35 % of the loss of the same rod model driven through the derived field history.
    flatley-henretty meets it; the limiting loop does not (the derivation over-predicts its loss), which is
    recorded and pinned as a disagreement, not asserted as agreement."""
    from magstab.validation.locked_cone import locked_cone_run

    out = {}
    for model in ("flatley-henretty", "limiting-loop"):
        r = locked_cone_run(model, orbits=6)
        sm, rows = r["summary"], r["rows"]
        ratio = sm["intake_per_orbit_J"] / sm["intake_derived_per_orbit_J"]
        out[model] = ratio
        key = f"locked_cone.{model}."
        measurement(key + "intake_uJ_per_orbit", 1e6 * sm["intake_per_orbit_J"],
                    f"2U on the locked cone, {model}: rods' intake per orbit, orbits 2-6 [uJ]")
        measurement(key + "intake_derived_uJ_per_orbit", 1e6 * sm["intake_derived_per_orbit_J"],
                    f"the same, the rod model driven through the derived field history [uJ]")
        measurement(key + "intake_sweep_only_uJ_per_orbit", 1e6 * sm["intake_sweep_only_per_orbit_J"],
                    f"the same without the turning's circling of the field line (the |B| sweep alone) [uJ]")
        measurement(key + "intake_ratio", ratio, f"{model}: measured over derived intake")
        measurement(key + "beta_max_deg", max(q["beta_max_deg"] for q in rows[1:]), "orbits 2-6: largest beta [deg]")
        measurement(key + "beta_min_deg", min(q["beta_min_deg"] for q in rows[1:]), "orbits 2-6: smallest beta [deg]")
        measurement(key + "beta_max_derived_deg", max(q["beta_max_derived_deg"] for q in rows[1:]),
                    "the derived history's largest beta [deg]")
        measurement(key + "beta_min_derived_deg", min(q["beta_min_derived_deg"] for q in rows[1:]),
                    "the derived history's smallest beta [deg]")
        measurement(key + "omega_ax_change_orbit1_deg_s", rows[0]["omega_ax_change_deg_s"],
                    "orbit 1: change of the axial spin [deg/s]")
        measurement(key + "omega_ax_change_orbit1_derived_deg_s", rows[0]["omega_ax_change_derived_deg_s"],
                    "orbit 1: the driven rods' axial impulse over I_x [deg/s]")
        measurement(key + "omega_ax_change_orbit6_deg_s", rows[-1]["omega_ax_change_deg_s"],
                    "orbit 6: change of the axial spin [deg/s]")
        measurement(key + "energy_change_uJ_per_orbit", 1e6 * sm["energy_change_per_orbit_J"],
                    "orbits 2-6: slope of the satellite's energy (kinetic + magnet's) [uJ/orbit]")
        measurement(key + "energy_swing_uJ", 1e6 * sm["energy_swing_J"], "orbits 2-6: range of that energy [uJ]")
        measurement(key + "H_field_change_pct_per_orbit", 100 * sm["H_field_change_per_orbit"] / r["H_field"],
                    "orbits 2-6: slope of the momentum along the field line [% of the start per orbit]")
        measurement(key + "sin_eps_max", r["turning_over_lock"], "largest derived sin(eps) along the run")
        measurement(key + "circling_deg", sm["circling_amplitude_deg"],
                    "orbits 2-6: amplitude of beta's change within a precession period [deg]")
        measurement(key + "circling_derived_deg", sm["circling_amplitude_derived_deg"],
                    "the same of the derived history (the lead eps) [deg]")
        measurement(key + "circling_swing_factor_deg", sm["circling_amplitude_swing_factor_deg"],
                    "the same with the circling scaled by ...turning_swing_factor [deg]")
        assert r["Omega_b_over_omega_p"] < 0.1  # the adiabatic premise holds on this case
    measurement("locked_cone.start_beta_deg", r["start_beta_deg"], "the start's cone angle [deg]")
    measurement("locked_cone.start_s_rel_deg_s", r["start_s_rel_deg_s"], "the start's relative spin [deg/s]")
    measurement("locked_cone.omega_p_deg_s", r["omega_p_deg_s"], "the start's precession rate [deg/s]")
    assert abs(out["flatley-henretty"] - 1.0) <= 0.35
    assert out["limiting-loop"] < 1.0  # the recorded disagreement: the derived loss is too large for the limiting loop


@pytest.mark.slow
def test_locked_cone_lifetime_against_a_run_to_its_end(measurement) -> None:
    """The 2U with limiting-loop rods started on the locked cone, 40 orbits: the cone closes (an orbit's largest
    magnet-to-field angle below validation.locked_cone.CLOSED_DEG) within the run, and the derived lifetime
    (...locked_lifetime with the derived drain of the momentum along the field line, ...turning_drain) is recorded
    beside it. The derived drain is the one whose limiting-loop loss the 6-orbit test finds too large, so no
    agreement is asserted: the test pins that the derived lifetime is the shorter (recorded, with the numbers, in
    docs/findings-derived.md). flatley-henretty: the derived drain is recorded; its cone does not close in 40 orbits."""
    from magstab.validation.locked_cone import locked_cone_run

    ll = locked_cone_run("limiting-loop", orbits=40, every=10)
    sm = ll["summary"]
    measurement("locked_cone.limiting-loop.closed_at_orbit", float(sm["closed_at_orbit"]),
                "2U, limiting loop: first orbit whose largest beta is below 10 deg")
    measurement("locked_cone.limiting-loop.lifetime_derived_orbits", sm["lifetime_derived_orbits"],
                "the same, ...locked_lifetime with the derived drain [orbits]")
    measurement("locked_cone.limiting-loop.H_field_change_pct_per_orbit_40",
                100 * sm["H_field_change_per_orbit"] / ll["H_field"], "orbits 2-40: slope of H_field [% of start/orbit]")
    measurement("locked_cone.limiting-loop.H_field_change_derived_pct_per_orbit",
                100 * sm["H_field_change_derived_per_orbit"] / ll["H_field"], "derived drain [% of start/orbit]")
    fh = locked_cone_run("flatley-henretty", orbits=40, every=10)
    sf = fh["summary"]
    measurement("locked_cone.flatley-henretty.lifetime_derived_orbits", sf["lifetime_derived_orbits"],
                "2U, flatley-henretty: ...locked_lifetime with the derived drain [orbits]")
    measurement("locked_cone.flatley-henretty.H_field_change_pct_per_orbit_40",
                100 * sf["H_field_change_per_orbit"] / fh["H_field"], "orbits 2-40: slope of H_field [% of start/orbit]")
    measurement("locked_cone.flatley-henretty.H_field_change_derived_pct_per_orbit",
                100 * sf["H_field_change_derived_per_orbit"] / fh["H_field"], "derived drain [% of start/orbit]")
    assert sm["closed_at_orbit"] is not None and sf["closed_at_orbit"] is None
    assert sm["lifetime_derived_orbits"] < sm["closed_at_orbit"]


@pytest.mark.parametrize("change, reason", [
    ({"satellite": {"inertia_kg_m2": [0.010, 0.012, 0.004]}}, "symmetric about its magnet axis"),
    ({"satellite": {"inertia_kg_m2": [0.008, 0.008, 0.012]}}, "oblate"),
    ({"rods": []}, "no rods"),
])
def test_cone_rows_do_not_apply_outside_the_premises(change: dict, reason: str) -> None:
    import copy

    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.locked_cone import LOCKED_CASE, cone_rows

    raw = {**copy.deepcopy(LOCKED_CASE), **change}
    rows = cone_rows(config_from_dict(raw))
    assert len(rows) == 1 and rows[0][1].startswith("does not apply") and reason in rows[0][1]


@pytest.mark.slow
def test_cone_rows_of_the_2u_give_the_lock_time_and_the_lifetime() -> None:
    """The report rows on the 2U (docs/passive.md's case, its 5 deg/s tumble as the start): the band of cone rates,
    the rod lock time from the start's axial spin, and (limiting-loop rods) a finite first-order lifetime."""
    import copy

    from magstab.validation.cases.config import config_from_dict
    from magstab.validation.locked_cone import cone_numbers
    from magstab.validation.rod_model_spread import SPREAD_CASE

    raw = copy.deepcopy(SPREAD_CASE)
    for r in raw["rods"]:
        r["hysteresis"] = "limiting-loop"
    n = cone_numbers(config_from_dict(raw))
    assert n["applies"]
    lo, hi = n["band_deg_s"]
    assert lo < n["rate_deg_s"] < hi and n["sin_eps"] < 1.0  # the target 0.3, or the band's bottom where it is above
    assert n["lock_time_s"] > 0 and n["lifetime_s"] is not None and n["lifetime_s"] > 0


@pytest.mark.slow
def test_the_locked_cone_block_of_docs_passive_is_current() -> None:
    from pathlib import Path

    from magstab.numeric.loop_work import render_blocks
    from magstab.validation.locked_cone import locked_cone_markdown

    page = Path(__file__).resolve().parents[2] / "docs" / "passive.md"
    text = page.read_text()
    assert render_blocks(text, {"locked-cone": locked_cone_markdown}) == text, \
        "run: python -m magstab.validation.locked_cone docs/passive.md"


def test_turning_swing_factor_is_the_bare_bodys_small_turning_limit(measurement) -> None:
    """``...turning_swing_factor`` against the exact rigid body (no rods) on a uniformly turning field line.

    The criterion fixed before the first comparison was 2 % at ``Omega_b/omega_p = 0.01``; that run gave 0.804
    against 0.786 (2.3 %, outside it), and the difference is first order in the turning (0.796 at 0.005, 0.821 at
    0.02). What is asserted, set after that, is the linear extrapolation to zero turning from 0.005 and 0.01, within
    1 %, and that the swing lies below the uniform picture's ``eps``.
    """
    from magstab.validation.locked_cone import turning_swing_run

    runs = {r: turning_swing_run(I_X, I_T, M, 2.33, r) for r in (0.005, 0.01, 0.02, 0.05)}
    for r, out in runs.items():
        measurement(f"locked_cone.bare_swing_over_eps.{r:g}", out["swing_over_eps"],
                    f"bare body on a uniformly turning field line, Omega_b/omega_p = {r:g}: swing over eps")
        measurement(f"locked_cone.bare_eps_deg.{r:g}", out["eps_deg"], f"the same run's eps [deg]")
    a, b = runs[0.005], runs[0.01]
    limit = 2 * a["swing_over_eps"] - b["swing_over_eps"]
    measurement("locked_cone.bare_swing_limit", limit, "linear extrapolation of the swing over eps to no turning")
    measurement("locked_cone.swing_factor_start", a["factor_derived"], "...turning_swing_factor on the start cone")
    assert limit == pytest.approx(a["factor_derived"], rel=0.01)
    assert b["swing_over_eps"] < 0.9
