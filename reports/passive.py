"""The stability-margin report of a passive (permanent magnet + hysteresis rods) satellite: its sections.

The numbers are :func:`magstab.reports.passive_numbers.passive_numbers`'s; this module only
formats them, in the order of the issue: the magnet (eta, delta), the forced motion of the
oriented axis (the Munin paper's Fig. 5 on the full model, with the Hill equation's resonances
beside it), the transient (the averaged decay law ``munin.theta.cone`` beside a full simulation
with rods) and the rod design checks.
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from magstab.reports.passive_numbers import PAPER_RESONANCES, PassiveNumbers, passive_numbers  # noqa: E402
from magstab.validation.document import Callout, Section, Table, figure_from_matplotlib  # noqa: E402

__all__ = ["NEAREST_MARKS", "passive_margins", "passive_sections", "settling_figure"]

#: Resonance marks shown either side of the satellite's eta (the rest are in margins.json).
NEAREST_MARKS = 3


def passive_margins(cfg: Any) -> dict[str, Any]:
    """Every number of the passive report, as plain JSON-able data (plots under ``_plots``).

    :meth:`PassiveNumbers.to_dict` of :func:`~magstab.reports.passive_numbers.passive_numbers`.

    Parameters
    ----------
    cfg : magstab.validation.cases.config.CaseConfig
        A passive case (``cfg.kind == "passive"``).

    Returns
    -------
    dict
        ``magnet`` (eta, delta, ...), ``forced_motion`` (folds, Hill and out-of-plane resonances,
        the case's orbit and multipliers, the nearest resonance), ``transient`` (munin.theta.cone
        for this satellite, the full simulation with rods), ``rods`` (design checks per group),
        ``problems`` and ``unchecked``; ``_plots`` holds non-JSON data for the figures.

    Raises
    ------
    InputError
        ``cfg`` is not a passive case.
    """
    return passive_numbers(cfg).to_dict()


def _fmt_list(xs, digits=4) -> str:
    return ", ".join(f"{x:.{digits}g}" for x in xs) if xs else "none"


def passive_sections(cfg: Any, margins: PassiveNumbers | dict[str, Any]) -> tuple[list[Section], list[str]]:
    """Document sections of the passive report, and the problems to state at the top.

    Parameters
    ----------
    cfg : CaseConfig
    margins : PassiveNumbers or dict
        From :func:`~magstab.reports.passive_numbers.passive_numbers` (or :func:`passive_margins`)
        for the same ``cfg``.

    Returns
    -------
    sections : list of Section
    problems : list of str
        Physical inconsistencies (no magnet, a rod along the magnet axis, eta within
        :data:`~magstab.reports.passive_numbers.RESONANCE_MARGIN` of a resonance or no forced
        motion at all, delta not small), each with what to change.
    """
    n = margins if isinstance(margins, PassiveNumbers) else PassiveNumbers.from_dict(margins)
    if n.magnet is None:
        return [Section("Passive magnetic attitude control", ["Nothing to analyse without a magnet."])], list(n.problems)
    sections = [_settling_section(cfg, n), _magnet_section(cfg, n), _forced_section(cfg, n), _transient_section(cfg, n),
                _rods_section(cfg, n)]
    sections = [x for x in sections if x is not None]
    return sections, list(n.problems)


def _hours_days(t: dict[str, Any] | None) -> str:
    if not t or t.get("hours") is None:
        return "not within the run"
    return f"{t['hours']:.3g} h = {t['days']:.3g} days ({t['orbits']:.4g} orbits)"


def _settling_section(cfg: Any, n: PassiveNumbers) -> Section | None:
    """This satellite as configured: when the magnet follows the field."""
    st = n.settling
    if st is None:
        return None
    s = Section("This satellite: time to acquire the field")
    full, avg = st["full"], st["averaged"]
    s.add(f"The case as configured (initial attitude and rate, its rods, {full['days']:.3g} days = "
          f"{full['orbits']:.4g} orbits, RK4 {full['step_s']:g} s): the time after which the per-orbit maximum "
          "magnet-to-field angle stays below each threshold. The averaged fast path (`magstab simulate CASE "
          "--averaged`: the rods' work averaged over the fast motion, with the spin about the magnet axis carried "
          "when the start librates) is beside it; its measured errors against full simulations are in the README "
          "(*Passive transients and the averaged fast path*), and where the two differ a full run decides.")
    rows = []
    for thr in st["thresholds_deg"]:
        key = f"{thr:g}_deg"
        a = avg.get(key) if avg.get("applies") else None
        rows.append([f"below {thr:g} deg", _hours_days(full["acquisition"].get(key)),
                     (f"{a['hours']:.3g} h = {a['days']:.3g} days" if a else
                      (f"not within {avg['days']:g} days" if avg.get("applies") else "—"))])
    s.add(Table(["field acquisition", f"full simulation ({full['days']:.3g} days)", "averaged fast path"], rows))
    ens = st.get("ensemble")
    if ens:
        s.add(_ensemble_table(ens))
    if "per_orbit_max_deg" in full:
        s.add(figure_from_matplotlib(settling_figure(full, ens, avg if avg.get("applies") else None),
                                     "The whole run: per-orbit maximum and mean magnet-to-field angle of the case as "
                                     "configured, the ensemble's per-orbit p10-p90 band of the maximum, and the averaged "
                                     "fast path; right: the ensemble's settling-time CDF per threshold.", "passive_settling"))
    s.add(Table(["at the end of the full run", "value"], [
        ["max magnet-to-field angle over the last orbit [deg]", full["final_orbit_max_magnet_to_field_deg"]],
        ["rate about the magnet axis, last orbit [deg/s]", full["final_orbit_rate_about_magnet_deg_s"]],
        ["full simulation wall time [s]", full["wall_s"]],
    ]))
    if full.get("energy"):
        s.add(_energy_table(full["energy"]))
        c = full["energy"]
        if c.get("closes") is False:
            s.add(Callout("warn", f"The energy budget does not close: its residual is "
                                  f"{100 * c['residual_over_dissipation']:.3g} % of the rods' dissipation per day "
                                  f"({c['criterion']}); the run's step measures the answer as much as the rods: "
                                  "halve run.step_s and compare."))
    if any(full["acquisition"].get(f"{thr:g}_deg", {}).get("hours") is None for thr in st["thresholds_deg"]):
        s.add(Callout("warn", f"The full simulation ({full['days']:.3g} days, the case's run.orbits) ends before the magnet "
                              "has acquired the field within every threshold: lengthen run.orbits for the full model's answer."))
    if not avg.get("applies"):
        s.add(Callout("warn", f"The averaged fast path does not apply to this case: {avg['reason']}"))
    else:
        sp = avg.get("small_parameter", {})
        s.add(f"Averaged path: the {avg.get('model', '')} model ({avg.get('why', '')}). Its small parameters: "
              + ", ".join(f"{k} {v:.2g}" for k, v in sp.items()) + ".")
    return s


def settling_figure(full: dict[str, Any], ens: dict[str, Any] | None, avg: dict[str, Any] | None):
    """The settling figure: the whole run per orbit, the ensemble band, the averaged path; the CDF.

    Parameters
    ----------
    full : dict
        ``per_orbit_end_days``, ``per_orbit_max_deg``, ``per_orbit_mean_deg`` of the nominal run.
    ens : dict or None
        The ensemble block (:meth:`magstab.validation.runs.ensemble.EnsembleAnswer.to_dict`).
    avg : dict or None
        The averaged path's block with its ``series`` (``t_days``, ``theta_deg``).
    """
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10.5, 3.6), gridspec_kw={"width_ratios": [2.2, 1]})
    days = np.asarray(full["per_orbit_end_days"])
    if ens and ens.get("per_orbit"):
        po = ens["per_orbit"]
        n = min(len(days), len(po["max_angle_p10_deg"]))
        ax.fill_between(days[:n], po["max_angle_p10_deg"][:n], po["max_angle_p90_deg"][:n], color="C0", alpha=0.25,
                        step="pre", label=f"ensemble p10-p90 of the per-orbit max ({ens['members']} members)")
    ax.step(days, full["per_orbit_max_deg"], where="pre", color="C0", lw=1.2, label="this run: per-orbit max")
    ax.step(days, full["per_orbit_mean_deg"], where="pre", color="C2", lw=1.0, label="this run: per-orbit mean")
    if avg and avg.get("series"):
        sr = avg["series"]
        th = np.array([np.nan if v is None else v for v in sr["theta_deg"]], dtype=float)
        ax.plot(sr["t_days"], th, color="C3", lw=1.0, ls="--", label="averaged fast path")
        ax.set_xlim(0, days[-1] if days.size else None)
    ax.set_xlabel("time [days]")
    ax.set_ylabel("magnet-to-field angle [deg]")
    ax.set_ylim(0, 180)
    ax.legend(fontsize=7, loc="upper right")
    if ens:
        for j, (thr, r) in enumerate(ens["thresholds"].items()):
            v = np.sort([np.inf if x is None else x / 86400.0 for x in r["members_s"]])
            frac = np.arange(1, v.size + 1) / v.size
            fin = np.isfinite(v)
            ax2.step(np.concatenate([[0.0], v[fin]]), np.concatenate([[0.0], frac[fin]]), where="post", color=f"C{j}",
                     label=f"below {thr} deg")
        ax2.set_xlim(0, ens["run_end_days"])
        ax2.set_ylim(0, 1)
        ax2.set_xlabel("settling time [days]")
        ax2.set_ylabel("fraction of members settled")
        ax2.legend(fontsize=7, loc="upper left")
    else:
        ax2.set_axis_off()
    fig.tight_layout()
    return fig


def _ensemble_table(ens: dict[str, Any]) -> Table:
    """The settling-time distribution (the full run above is one of its members)."""

    def d(x):
        return "after the run's end" if x is None else f"{x / 86400.0:.3g} days"

    rows = []
    for thr, r in ens["thresholds"].items():
        lo, hi = r["median_interval_s"]
        rows.append([f"below {thr} deg", d(r["median_s"]), f"{d(lo)} .. {d(hi)}", f"{d(r['p10_s'])} .. {d(r['p90_s'])}",
                     f"{100 * r['fraction_by_end']:.3g} %"])
    note = "" if ens["converged"] else " (the median's interval is not within +-10 %)"
    return Table([f"ensemble of {ens['members']} members{note}", "median", "median's 90 % interval", "p10 .. p90",
                  f"settled by the end ({ens['run_end_days']:.3g} days)"], rows)


def _energy_table(c: dict[str, Any]) -> Table:
    """The energy budget of the full run: where the energy went, and the closure residual."""

    def per_day(j: float) -> str:
        return f"{j / c['days']:.4g} J/day" if c["days"] > 0 else "-"

    rows = [["change of E (kinetic + magnet's -m.B + gravity gradient)", per_day(c["energy_change_J"])]]
    from magstab.numeric.energy_ledger import explicit_state, work_state
    from magstab.numeric.torques import GravityGradient, Magnet, Rods

    meaning = {work_state(Rods.label): "rods' torque work (w.tau)",
               explicit_state(Magnet.label): "the orbiting field's work on the magnet (-m.dB/dt)",
               explicit_state(GravityGradient.label): "the turning radius's work on the gravity gradient"}
    for k, v in c["works_J"].items():
        rows.append([meaning.get(k, f"{k} (work)"), per_day(v)])
    ax = c.get("axial") or {}
    if ax.get("defined"):
        rows.append(["of the rods' work: about the magnet axis (the axial spin's energy)",
                     per_day(sum(ax["axial_works_J"].values()))])
        rows.append(["of the rods' work: transverse", per_day(sum(ax["transverse_works_J"].values()))])
    rows.append(["closure residual E(t) - E(0) - works", f"{c['residual_J_per_day']:.3g} J/day"])
    ratio = c.get("residual_over_dissipation")
    rows.append(["residual / rods' dissipation", "undefined (no dissipation)" if ratio is None else f"{100 * ratio:.3g} %"])
    return Table([f"energy budget of the full run ({c['days']:.3g} days)", "mean per day"], rows)


def _magnet_section(cfg: Any, n: PassiveNumbers) -> Section:
    mag = n.magnet
    s = Section("Magnet: eta and delta")
    s.add(Table(["quantity", "value", "source"], [
        ["dipole |m| [A m²]", mag["dipole_A_m2"], "config"],
        ["magnet axis (body)", np.round(mag["axis_body"], 4).tolist(), "config"],
        ["H0 = μ_e/(μ0 r³) [A/m]", mag["H0_A_m"], "config.derived"],
        ["B (transverse moment in η) [kg m²]", mag["B_eta_kg_m2"], "mean of the two transverse moments"],
        ["η = μ0 m H0/(B ω0²)", mag["eta"], "config.derived"],
        ["η (registry munin.params.eta)", mag["eta_registry"], "derived expression, compiled"],
        ["δ = 1/√η", mag["delta"], "the small parameter of the averaging"],
    ]))
    return s


def _forced_section(cfg: Any, n: PassiveNumbers) -> Section:
    fm = n.forced_motion
    s = Section("Forced periodic motion of the oriented axis (Munin Fig. 5)")
    if not fm.get("computed"):
        s.add(Callout("warn", f"Not computed: {fm.get('reason')}"))
        return s
    s.add(
        f"Computed on the full 7-state model (quaternion, body rate; magnet, "
        f"{'gravity gradient, ' if cfg.gravity_gradient else ''}no rods) in the direct dipole on a polar orbit at "
        f"{cfg.orbit.altitude_km:g} km, the orbit in which the planar motion about the orbit normal is invariant "
        f"(body axis {np.round(fm['normal_axis_body'], 3).tolist()} along the normal). The equations are periodic "
        "with half the orbital period (the dipole field is even in the position), so the forced motion is shot "
        f"over T/2 with RK4 ({fm['n_steps_per_half_orbit']} steps) and continued in η by pseudo-arclength. "
        "Amplitude = max over the period of the angle between the magnet and the field."
    )
    if cfg.orbit.inclination_deg != 90.0 or not cfg.field.part.axial_dipole:
        s.add(Callout("warn",
                      f"This case flies i = {cfg.orbit.inclination_deg:g} deg in the {cfg.field.model} field: the "
                      "characteristic below is the polar-orbit/direct-dipole idealisation of Fig. 5. Out-of-plane "
                      "forcing (∝ cos i, the dipole tilt, the Earth's rotation) is not in it; the spatial forced "
                      "motion of an inclined orbit is not computed."))
    s.add(figure_from_matplotlib(_forced_figure(cfg, n), "Amplitude of the planar forced motion versus η "
                                 "(full model), with folds and the Hill-equation resonances; lower panel: trace of "
                                 "the planar monodromy, full model vs Hill equation.", "passive_forced_amplitude"))
    rows = []
    for f in fm["folds"]:
        rows.append(["fold (full model)", f["eta"], f["amplitude_deg"], f["detail"]])
    for e in fm["hill_plus_one"]:
        rows.append(["multiplier +1 (Hill, zero amplitude)", e, "—", "linear forced response unbounded"])
    for e in fm["hill_minus_one"]:
        rows.append(["multiplier −1 (Hill, zero amplitude)", e, "—", "edge of parametric instability (tongue not resolved)"])
    for d in fm["out_of_plane_near_resonance"]:
        rows.append([f"out-of-plane multiplier {d['multiplier']:+.0f} (full model)", d["eta"], "—",
                     f"nutation-pair trace {d['trace']:.5f}: spatial motions can branch off"])
    rows.sort(key=lambda r: r[1])
    # the marks nearest this satellite's eta (an engineer's question: how far is the next one?);
    # the whole list is in margins.json
    eta = n.magnet["eta"]
    below = [r for r in rows if r[1] <= eta][-NEAREST_MARKS:]
    above = [r for r in rows if r[1] > eta][:NEAREST_MARKS]
    shown = below + [["**this satellite**", eta, "", ""]] + above
    s.add(Table(["mark", "η", "amplitude [deg]", "note"], shown,
                caption=f"The {len(below) + len(above)} marks nearest this satellite's η = {eta:.4g} of {len(rows)} in "
                        f"η ∈ [{fm['eta_range'][0]:.4g}, {fm['eta_range'][1]:.4g}] (all of them: margins.json, "
                        f"forced_motion). Paper (Section 2, for Munin): in plane {PAPER_RESONANCES['in plane']}, out of "
                        f"plane {PAPER_RESONANCES['out of plane']}."))
    s.add(_claims_table(fm))
    case = fm.get("case", {})
    if "error" not in case:
        near = fm.get("nearest_resonance") or {}
        s.add(Table(["quantity", "value"], [
            ["η of this satellite", case["eta"]],
            ["forced amplitude [deg]", case["amplitude_deg"]],
            ["nearest resonance η", near.get("eta", "—")],
            ["distance to it (η, relative)", f"{near.get('distance', float('nan')):+.4g}, "
                                             f"{100 * near.get('relative_distance', float('nan')):+.2f}%"],
            ["planar multipliers", _fmt_c(case["planar_multipliers"])],
            ["planar trace, det", f"{case['planar_trace']:.6f}, {case['planar_det']:.9f}"],
            ["out-of-plane multipliers", _fmt_c(case["out_of_plane_multipliers"])],
            ["renormalisation multiplier", case["renormalisation_multiplier"]],
            ["largest modulus", case["max_modulus"]],
        ], caption="The forced motion at this satellite's η."))
        if case["neutrally_stable"]:
            s.add(Callout("ok",
                          "Neutrally stable: all Floquet multipliers on the unit circle (to the RK4's own dissipation, "
                          f"|μ| − 1 = {case['max_modulus'] - 1:.1e}); without rods the system is conservative, so the "
                          "damping comes from the rods. The multiplier 0 is the quaternion renormalisation (the norm "
                          "direction is projected out each step), not a property of the motion; for an axisymmetric "
                          "satellite two multipliers are exactly +1 (the spin angle about the magnet axis is cyclic)."))
        else:
            s.add(Callout("bad", f"Unstable forced motion: largest multiplier modulus {case['max_modulus']:.6g}."))
    return s


def _claims_table(fm: dict[str, Any]) -> Table:
    """The paper's statements about Fig. 5 beside what the full model gives for this satellite."""
    rows = []
    folds = [f["eta"] for f in fm["folds"]]
    oop = [d["eta"] for d in fm["out_of_plane_near_resonance"] if d["multiplier"] > 0]
    for label, values, ours, hill in (
        ("in-plane resonances", PAPER_RESONANCES["in plane"], folds, fm["hill_plus_one"]),
        ("out-of-plane resonances", PAPER_RESONANCES["out of plane"], oop, []),
    ):
        for v in values:
            near = min(ours, key=lambda e: abs(e - v)) if ours else None
            nh = min(hill, key=lambda e: abs(e - v)) if len(hill) else None
            if near is None or abs(near - v) > 0.1 * v:
                rows.append([f"{label}: η ≈ {v:g}", "outside the computed range" if near is None else f"{near:.4g}",
                             "—", "not checked here"])
                continue
            rows.append([f"{label}: η ≈ {v:g}", f"{near:.4g}", f"{nh:.4g}" if nh is not None else "—",
                         f"{100 * (near - v) / v:+.1f}% (the paper quotes two digits)"])
    if "amplitude_exponent" in fm:
        mins = fm["inter_resonance_minima"]
        rows.append(["amplitude decreases ∝ 1/η",
                     f"A·η at the minima between resonances: {_fmt_list([d['amplitude_times_eta'] for d in mins])} deg "
                     f"at η = {_fmt_list([d['eta'] for d in mins])} (log-log slope {fm['amplitude_exponent']:.3f})",
                     f"limit max|ψ''/N| = {fm['amplitude_times_eta_limit_deg']:.4g} deg",
                     f"agrees asymptotically: A·η = {fm['amplitude_times_eta_limit_deg']:.4g} + "
                     f"{fm['amplitude_times_eta_correction']:.4g}/η fits to "
                     f"{fm['amplitude_times_eta_fit_residual_deg']:.2g} deg; at finite η the decrease is steeper"])
    return Table(["paper (Munin, Section 2)", "full model", "Hill (zero amplitude)", "comparison"], rows,
                 caption="The paper's numbers are for the Munin satellite in a polar orbit; the planar characteristic "
                         "of an axisymmetric satellite depends on η alone, so they apply to every such satellite.")


def _fmt_c(zs) -> str:
    return ", ".join(f"{a:.5f}{b:+.5f}i" for a, b in zs)


def _forced_figure(cfg: Any, n: PassiveNumbers):
    plots = n.plots["forced"]
    fm = n.forced_motion
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
    for k, b in enumerate(plots["branches"]):
        amp = np.ma.masked_where(~b.stable, b.amplitude_deg)
        ax.plot(b.eta, amp, "C0-", lw=1.6, label="neutrally stable" if k == 0 else None)
        amp_u = np.ma.masked_where(b.stable, b.amplitude_deg)
        ax.plot(b.eta, amp_u, "C3--", lw=1.2, label="unstable" if k == 0 else None)
        ax2.plot(b.eta, b.planar_trace, "C0-", lw=1.0, label="full model" if k == 0 else None)
    for k, f in enumerate(fm["folds"]):
        ax.plot(f["eta"], f["amplitude_deg"], "kx", ms=8, mew=2, label="fold" if k == 0 else None)
    for k, e in enumerate(fm["hill_plus_one"]):
        ax.axvline(e, color="C2", ls=":", lw=1, label="Hill multiplier +1" if k == 0 else None)
    for k, d in enumerate(fm["out_of_plane_near_resonance"]):
        ax.plot(d["eta"], 0.5, "m^", ms=7, label="out-of-plane ±1" if k == 0 else None)
    ax.axvline(n.magnet["eta"], color="k", lw=1.5, alpha=0.5, label=f"this satellite (η = {n.magnet['eta']:.4g})")
    ax.set_ylabel("amplitude max |α| [deg]")
    ax.set_yscale("log")
    ax.set_ylim(0.3, 40)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    hill = plots["hill"]
    ax2.plot(hill["eta"], hill["trace"], "C2-", lw=0.8, alpha=0.8, label="Hill equation (zero amplitude)")
    ax2.axhline(2, color="k", lw=0.5)
    ax2.axhline(-2, color="k", lw=0.5)
    ax2.set_ylim(-2.5, 2.5)
    ax2.set_xlabel("η = μ0 m H0 / (B ω0²)  [-]")
    ax2.set_ylabel("planar trace [-]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8, loc="lower right")
    return fig


def _transient_section(cfg: Any, n: PassiveNumbers) -> Section:
    tr = n.transient
    s = Section("The paper's averaged decay law (Rayleigh rods on the circular cone)")
    if tr["epsbar"] is None:
        s.add(Callout("warn", "This law does not apply to this satellite's rods (it needs Rayleigh rods with a Rayleigh "
                              "constant): the curves below are the law's for other ε̄, not this satellite. This "
                              "satellite's own time to acquire the field is in the section above."))
    s.add(
        "munin.theta.cone: on the circular cone (A1 = A2, θ = π/2 of the averaged two-rod system (11)), "
        "Θ(u) = 3π Θ0 δ √ρ0 / (√ρ (2 I(u) Θ0 ε̄ √ρ0 + 3π δ)), I(u) = ∫ N^(9/4) du, ρ = N^(1/2). "
        "The decay is algebraic in I(u); the paper's printed (16) is exponential — the derivation "
        "disagrees with the print and is used here (see the registry note)."
    )
    rows = [
        ["start, target deviation [deg]", f"{tr['start_deg']:g}, {tr['target_deg']:g}"],
        ["start / δ", tr["start_over_delta"]],
        ["ε̄ = α_R V_b H0² / m", tr["epsbar"] if tr["epsbar"] is not None else "—"],
        ["ε̄ from", tr["epsbar_source"]],
        ["time to reach the target", _orbits_hours(tr.get("orbits_to_target"), n.orbit_period_s) if tr["epsbar"] else "—"],
        ["ε̄ that reaches it in one week", tr.get("epsbar_for_one_week", "—")],
    ]
    if tr.get("epsbar_material_alpha") is not None:
        rows.append(["ε̄ with the material's α_R (the paper's definition, no demagnetisation)",
                     tr["epsbar_material_alpha"]])
        rows.append(["time to reach the target with it", _orbits_hours(tr.get("orbits_to_target_material_alpha"), n.orbit_period_s)])
    sim = tr.get("full_simulation")
    if sim:
        rows.append([f"full model, max deviation per orbit [deg] ({sim['orbits']:g} orbits, step {sim['step_s']:g} s)",
                     _fmt_list(sim["max_deviation_per_orbit_deg"])])
        if "law_at_orbit_ends_deg" in sim:
            rows.append(["averaged law at the orbit ends [deg]", _fmt_list(sim["law_at_orbit_ends_deg"])])
    else:
        rows.append(["full simulation", "not run (no rods: nothing to damp)"])
    s.add(Table(["quantity", "value"], rows))
    if tr["start_over_delta"] > 2:
        s.add(Callout("warn", f"The start deviation is {tr['start_over_delta']:.1f} δ: the law is first order in δ "
                              "(deviations of order δ); far from the cone's premise the time is an order estimate."))
    s.add(figure_from_matplotlib(_transient_figure(cfg, n), "Averaged decay law Θ(u) and the time to reach the "
                                 "target deviation against ε̄.", "passive_transient"))
    return s


def _orbits_hours(x, period_s: float) -> str:
    if x is None:
        return "beyond the 400 orbits computed"
    return f"{x:.4g} orbits = {x * period_s / 3600.0:.3g} h"


def _transient_figure(cfg: Any, n: PassiveNumbers):
    tr = n.transient
    pl = n.plots["transient"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    u_orb = pl["u"] / (2 * math.pi)
    a1.plot(u_orb, pl["law_0.1"], color="0.6", ls="--", label="the paper's example ε̄ = 0.1 (not this satellite)")
    if pl["law_case"] is not None:
        a1.plot(u_orb, pl["law_case"], label=f"this satellite (ε̄ = {tr['epsbar']:.3g})")
    if pl.get("sim") is not None:
        so, sa = pl["sim"]
        a1.plot(so, sa, "k-", lw=0.5, alpha=0.6, label="full model with rods (magnet to field)")
        a1.set_xlim(0, max(float(so[-1]) * 1.5, 1.0))
    a1.axhline(tr["target_deg"], color="k", ls=":", lw=1)
    a1.set_xlabel("u / 2π [orbits]")
    a1.set_ylabel("Θ, axis deviation from H [deg]")
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    g = tr["orbits_to_target_vs_epsbar"]
    e = np.array(g["epsbar"])
    t = np.array([np.nan if x is None else x for x in g["orbits"]])
    a2.loglog(e, t, "C0.-")
    a2.axhline(tr["one_week_orbits"], color="C3", ls="--", lw=1, label="one week")
    if tr["epsbar"]:
        a2.axvline(tr["epsbar"], color="k", lw=1, label="this satellite")
    a2.set_xlabel("ε̄ [-]")
    a2.set_ylabel(f"orbits from {tr['start_deg']:g} to {tr['target_deg']:g} deg")
    a2.grid(True, which="both", alpha=0.3)
    a2.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _cone_table(cfg: Any) -> Table:
    """The magnet cone a slowing member can be trapped on: the rods' lock time and the locked cone's lifetime
    (:func:`magstab.validation.locked_cone.cone_rows`; "does not apply" with the reason outside its premises)."""
    from magstab.validation.locked_cone import cone_rows

    return Table(["the magnet cone about the field line (slow members)", "value", "source"], cone_rows(cfg),
                 caption="A body symmetric about its magnet axis can turn about the field line with the magnet on a "
                         "cone; the rods drain its relative spin in the lock time, and the field's turning then sets "
                         "how long the locked cone lasts (docs/findings-derived.md, 'The locked cone along an orbit').")


def _rods_section(cfg: Any, n: PassiveNumbers) -> Section:
    s = Section("Rod design checks")
    if not n.rods:
        s.add(Callout("warn", "No hysteresis rods: nothing damps the motion about the field."))
        return s
    rows = []
    for r in n.rods:
        app = r["apparent_permeability"]
        rows.append([
            r["group"], f"{r['count']} × {r['length_m'] * 100:.3g} cm", f"{r['elongation']:.4g}",
            f"{r['angle_to_magnet_deg']:.1f}",
            f"{r['demag_reading']:.4g} / {r['demag_exact_spheroid']:.4g} / {r['demag_used_by_model']:.4g}",
            _fmt_list(app), f"{100 * r['apparent_permeability_variation']:.2f}%" if r["apparent_permeability_variation"] is not None else "—",
            ", ".join(f"{v:.3g} @ {k} m" for k, v in r["magnet_field_max_A_m_at_ls_m"].items()),
            f"{r['ls_for_10pc_of_Hc_m']:.3g}" if r["ls_for_10pc_of_Hc_m"] is not None else "— (no H_c)",
            f"{r.get('rod_induction_at_2H0_T', float('nan')):.3g} (B_s {r['saturation_T']:g})" if r["saturation_T"] else "— (no B_s)",
            f"{r['t_fin_h']:.3g}" if "t_fin_h" in r else "—",
        ])
    s.add(Table(
        ["group", "rods", "p = l/d", "angle to magnet [deg]", "N: derived reading / spheroid / model",
         "apparent μ_r (μ_in, μ_max)", "μ_r variation", "magnet field along rod, max [A/m]",
         "l_s for < 10% H_c [m]", "rod B at 2H0 [T]", "t_fin [h]"],
        rows,
        caption="N: munin.rods.demagnetisation.reading — the printed ln(1.2p − 1)/p² is a misprint, the reading "
                "(ln(1.2p) − 1)/p² is used; the model integrates with the factor of the config's method. Magnet field: "
                "(17) at its maximum l_t = l_s/2, rod offset s = 0.2 rod lengths (the paper's layout; the config gives "
                "no rod positions). t_fin: munin.rods.t_fin with a parallelogram main loop of half-height "
                "μ0 μ_r,app · 1.5 H0 (capped at B_s) and the initial rate of the config.",
    ))
    s.add(_cone_table(cfg))
    return s
