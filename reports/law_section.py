"""The report section for the control laws B-cross, sign -Bdot and sampled -Bdot.

Rendering only: the numbers come from :func:`magstab.validation.law_predictions.law_numbers` (the
registered derivations ``bcross.*``, ``bdot_sign.*``, ``sampled_bdot.*`` evaluated at the case) and
the verdicts from :class:`magstab.validation.claims.Claim` objects the caller passes (a run's
``summary.json`` verdicts or :func:`magstab.validation.law_claims.law_claims`).
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from magstab.validation.document import Section, Table, fmt

__all__ = ["law_section"]


def _bcross_rows(n: dict[str, Any], cfg: Any) -> list[list[str]]:
    P = n["orbit_period_s"]
    rows = [
        ["gain k", f"{fmt(n['gain_N_m_s'])} N m s", "m = k (ω × B)/|B|², torque −k (ω − (ω·b) b)"],
        ["small parameter ε_c = k/(J_min ω0)", fmt(n["eps_c"]), "averaging over the orbit needs ε_c ≪ 1"],
        ["damping fractions f_j = 1 − eig⟨b bᵀ⟩", ", ".join(fmt(f) for f in n["fractions"]), "bcross.averaged.damping_fractions"],
    ]
    if n["isotropic"]:
        for f, tau in zip(n["fractions"], n["time_constants_s"]):
            rows.append([f"time constant (f = {fmt(f, 3)})", f"{fmt(tau)} s = {fmt(tau / 3600)} h = {fmt(tau / P)} orbits",
                         "J/(k f), exact in inertial axes for J1 = J2 = J3"])
    else:
        lo, hi = n["rate_bounds_1_s"]
        rows.append(["decay rates (slow motion)", f"between {fmt(lo)} and {fmt(hi)} 1/s",
                     "k f_min/J_max … k f_max/J_min; the values depend on the attitude"])
    tau = n["slowest_time_constant_s"]
    rows.append(["slowest time constant (bound)", f"{fmt(tau)} s = {fmt(tau / 3600)} h = {fmt(tau / P)} orbits",
                 "sets the final approach"])
    rows.append(["final rate", "0 deg/s (absolute)", f"det(I − ⟨b bᵀ⟩) = {fmt(n['det_I_minus_N'])} > 0: no undamped direction"])
    return rows


def _sign_rows(n: dict[str, Any], cfg: Any) -> list[list[str]]:
    rows = [
        ["dipole per axis m_max", f"{fmt(n['m_max_A_m2'])} A m²", "m_i = −m_max sign(dB_i/dt)"],
        ["mean |B × h| over the orbit", f"{fmt(n['mean_cross_field_T'] * 1e9)} nT", n["mean_cross_field_route"]],
        ["mean braking torque (4/π) m_max ⟨|B × h|⟩", f"{fmt(n['brake_torque_N_m'])} N m", "independent of the rate"],
        ["deceleration (about the max axis)", f"{fmt(n['deceleration_deg_s2'] * 3600)} deg/s per hour", "|ω| falls linearly"],
    ]
    if n.get("detumble_time_s", 0.0) > 0:
        t, P = n["detumble_time_s"], n["orbit_period_s"]
        rows.append([f"detumble {fmt(n['initial_rate_deg_s'], 3)} → {fmt(n['threshold_deg_s'], 3)} deg/s",
                     f"{fmt(t)} s = {fmt(t / 3600)} h = {fmt(t / P)} orbits", "bdot_sign.detumble_time"])
    rows.append(["small parameter ω0/ω_thr", fmt(n["omega0_over_threshold"]), "the tumble estimate needs it ≪ 1"])
    from magstab.validation.field_line_trap import trap_rows  # the field-line trap (continuous and sampled)

    rows += trap_rows(cfg)
    return rows


def _sampled_rows(s: dict[str, Any]) -> list[list[str]]:
    return [
        ["sampling period T_s, duty cycle d", f"{fmt(s['sample_period_s'])} s, {fmt(s['duty_cycle'])}", ""],
        ["lag L = (3 − d) T_s / 2", f"{fmt(s['lag_s'])} s", "difference midpoint → actuation window centre"],
        ["largest damped rate π/((3 − d) T_s)", f"{fmt(s['max_rate_deg_s'])} deg/s = {fmt(s['max_rate_omega0'])} ω0",
         "above it the sampled law spins the body up (aliasing)"],
        ["low-rate gain factor", fmt(s["low_rate_gain"]), "the braking at low rates is d times the continuous law's"],
        ["torque ratio at the initial rate", f"{fmt(s['ratio_at_initial_rate'])} at {fmt(s['initial_rate_deg_s'], 3)} deg/s",
         "damped" if s["initial_rate_damped"] else "NOT damped: the initial rate is above the limit"],
    ] + ([["detumble time with sampling", "not damped" if s["detumble_time_s"] is None else
           f"{fmt(s['detumble_time_s'])} s = {fmt(s['detumble_time_h'])} h = {fmt(s['detumble_time_orbits'])} orbits",
           s["detumble_note"]]] if "detumble_note" in s else [])


def law_section(cfg: Any, claims: Iterable[Any] = ()) -> Section | None:
    """The section "Control law: derived numbers" for a case with one of the new laws (else None).

    Parameters
    ----------
    cfg : CaseConfig
        The resolved case.
    claims : iterable of Claim
        Verdicts to show (``bcross.*``, ``bdot_sign.*``, ``sampled_bdot.*``); others are skipped.
    """
    from magstab.validation.law_predictions import law_numbers

    n = law_numbers(cfg)
    if n is None:
        return None
    sec = Section(f"Control law {n['law']!r}: derived numbers")
    sec.add("Numbers for this satellite from the registered derivations (symbolic/derived/bcross.md, bdot_sign.md, "
            "sampled_bdot.md), with the small parameters that bound them.")
    rows: list[list[str]] = []
    own_rows = law_rows_of().get(cfg.control.part)
    if own_rows is not None:
        rows += own_rows(n, cfg)
    if "sampled" in n:
        rows += _sampled_rows(n["sampled"])
    sec.add(Table(["quantity", "value", "note"], rows))
    if n.get("field_note"):
        sec.add("Note: " + n["field_note"] + ".")
    mine = [c for c in claims if str(c.name).split(".", 1)[0] in ("bcross", "bdot_sign", "sampled_bdot")]
    if not mine:
        sec.add("The derivations' checks against full simulations are judged by `magstab validate` (section "
                "'Control laws against their derivations') and, for this case's run, by `magstab simulate` (claims).")
    else:
        sec.add(Table(["claim", "prediction", "simulation", "tolerance", "verdict", "why"],
                      [[c.name, fmt(c.prediction), fmt(c.simulation), fmt(c.tolerance), c.verdict, c.reason] for c in mine]))
    return sec


def law_rows_of() -> dict[type, Any]:
    """The rows of a law's own derived numbers, by law class (the laws of
    :func:`magstab.validation.law_predictions.law_numbers_of`)."""
    from magstab.numeric.torques import BCross, BDotSign

    return {BCross: _bcross_rows, BDotSign: _sign_rows}
