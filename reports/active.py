"""The stability-margin report of an active (-Bdot) satellite: its sections.

The numbers are :func:`magstab.reports.active_numbers.active_numbers`'s; this module only formats
them: which axis the satellite ends up spinning about and whether that spin is asymptotically
stable, the distance to the nearest stability boundary in the (lambda_A, lambda_B) plane, the
exponents against the gain, the gain design from full simulations, and the periodic final motion.
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from magstab.reports.active_numbers import ActiveNumbers, active_numbers  # noqa: E402
from magstab.reports.gain_section import gain_design_section  # noqa: E402
from magstab.validation.document import Section, Table, figure_from_matplotlib  # noqa: E402

__all__ = ["active_margins", "active_sections"]


def active_margins(cfg: Any) -> dict[str, Any]:
    """Every number of the active report, as plain JSON-able data (plots under ``_plots``).

    :meth:`ActiveNumbers.to_dict` of :func:`~magstab.reports.active_numbers.active_numbers`.

    Parameters
    ----------
    cfg : magstab.validation.cases.config.CaseConfig
        An active case.
    """
    return active_numbers(cfg).to_dict()


def active_sections(cfg: Any, m: ActiveNumbers | dict[str, Any]) -> tuple[list[Any], list[str]]:
    """Document sections of the active report, and the problems to state at the top.

    Parameters
    ----------
    cfg : CaseConfig
    m : ActiveNumbers or dict
        From :func:`~magstab.reports.active_numbers.active_numbers` (or :func:`active_margins`)
        for the same ``cfg``.
    """
    n = m if isinstance(m, ActiveNumbers) else ActiveNumbers.from_dict(m)
    problems = list(n.problems)
    ax_max = n.axes[2]
    repeated = n.inertia_shape in ("prolate", "spherical")
    plots = n.plots
    secs = []

    s1 = Section("Final spin axis and its stability")
    s1.add(
        "The -Bdot law damps the rates down to a slow spin at about twice the orbital rate. Linearising "
        "the full equations about that spin (bdot.linearized, preprint (2.2)) for each principal axis in "
        f"turn gives the table below (cone model, eps_cone = {n.eps_cone:.4g}, Theta = {n.Theta_deg:.2f} deg)."
    )
    rows = []
    for a in n.axes:
        rows.append([
            a["axis"], f"{a['moments_ABC'][2]:.4g}", a["lambda_A"], a["lambda_B"],
            "yes" if a["sign_condition"] else "no", a["hurwitz_margin"], f"Δ{a['hurwitz_margin_index']}",
            a["verdict"],
        ])
    s1.add(Table(
        ["spin axis", "C [kg m²]", "λ_A", "λ_B", "λ_A<0<λ_B", "min Hurwitz (scaled)", "at", "verdict"],
        rows, caption="Candidate spin axes (bdot.stable_axis: only λ_A < 0 < λ_B, i.e. the max axis, is stable)",
        row_classes=[{"stable": "ok", "neutral": "warn"}.get(a["verdict"], "bad") for a in n.axes],
    ))
    if repeated:
        s1.add(
            f"This body is {n.inertia_meaning}. The linearisation about any one axis of the largest "
            "moment's eigenspace therefore has a neutral exponent (zero real part): the spin settles about "
            "*some* axis of that space, which one depends on the initial conditions, and no gain makes one "
            "axis asymptotically stable. That is not a failure of detumbling: the meaningful quantities are "
            "the spin rate and the spin axis's angle to the orbit normal (summary.json: "
            "spin_axis_to_orbit_normal_deg), which the averaged prediction below gives."
        )
    rows = []
    for (re, im), z, tc in zip(ax_max["poles"], ax_max["damping_ratio"], ax_max["time_constant_orbits"]):
        rows.append([f"{re:.4g} {'+' if im >= 0 else '−'} {abs(im):.4g}j", z, tc])
    s1.add(Table(["exponent λ (per rad of u)", "damping ratio", "time constant [orbits]"], rows,
                 caption="Max-axis spin: python-control poles of the linear model (agree with the roots of bdot.charpoly)"))
    s1.add(Table(["Δ1", "Δ2", "Δ3", "Δ4", "Δ5"], [ax_max["hurwitz_determinants"]],
                 caption="Routh–Hurwitz determinants of the characteristic polynomial (max axis)"))
    secs.append(s1)
    if n.spin_phase:
        from magstab.reports.spin_phase_section import phase_section

        secs.append(phase_section(n.spin_phase, n.orbit_period_s))

    s2 = Section("Distance to the stability boundary")
    lA, lB, margin, ok = plots["map"]
    fig, ax = plt.subplots(figsize=(6.2, 5.2))
    stable = np.where(ok, np.where(margin > 0, 1.0, 0.0), np.nan)
    ax.contourf(lA, lB, stable, levels=[-0.5, 0.5, 1.5], colors=["#f3c4c4", "#cfe8cf"])
    ax.contour(lA, lB, np.where(ok, 1.0, 0.0), levels=[0.5], colors="k", linewidths=0.8)
    for a, mk in zip(n.axes, ["v", "s", "*"]):
        ax.plot(a["lambda_A"], a["lambda_B"], mk, ms=11 if mk == "*" else 8, color="C0" if a["stable"] else "C3",
                label=f"spin about {a['axis']} axis")
    ax.set_xlabel("λ_A = (B − C)/A  [-]")
    ax.set_ylabel("λ_B = (C − A)/B  [-]")
    ax.set_title("Stable (green) / unstable (red) spin; black: physical-body boundary")
    ax.legend(loc="lower left", fontsize=8)
    s2.add(figure_from_matplotlib(fig, "Stability of the final spin over the (λ_A, λ_B) plane at this orbit and gain", "lambda_map"))
    s2.add(f"Distance from this satellite's max-axis point to the nearest stability boundary: "
           f"{n.stability_boundary_distance:.3g} (in λ units).")
    secs.append(s2)

    s3 = Section("Exponents against the gain")
    loci, eps_grid = plots["loci"], plots["eps_grid"]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for j in range(loci.shape[1]):
        ax[0].plot(loci[:, j].real, loci[:, j].imag, ".", ms=2)
    # the current gain's exponents are the max-axis poles already computed (python-control)
    cur = np.array([complex(re_, im_) for re_, im_ in ax_max["poles"]])
    ax[0].plot(cur.real, cur.imag, "kx", ms=9, label="current gain")
    ax[0].axvline(0, color="k", lw=0.6)
    ax[0].set_xlim(min(-1.0, 3 * float(cur.real.min())), 0.1)
    ax[0].set_xlabel("Re λ [per rad of orbit]")
    ax[0].set_ylabel("Im λ [per rad of orbit]")
    ax[0].legend()
    ax[0].set_title("Root locus over eps")
    ax[1].semilogx(eps_grid, np.min(-loci.real, axis=1))
    ax[1].axvline(n.eps_cone, color="k", ls="--", lw=0.8, label="current")
    if math.isfinite(n.gain["best_eps"]):
        ax[1].axvline(n.gain["best_eps"], color="C2", ls=":", label="best")
    ax[1].set_xlabel("eps_cone = k B0² / (C ω0)  [-]")
    ax[1].set_ylabel("slowest decay rate min(−Re λ)  [per rad]")
    ax[1].legend()
    s3.add(figure_from_matplotlib(fig, "Exponents of the max-axis spin against the gain", "root_locus"))
    g = n.gain
    if math.isfinite(g["best_eps"]):
        s3.add(Table(["", "eps_cone", "k [A m² s/T]", "slowest decay [per rad]"], [
            ["current", g["current_eps"], g["current_k"], ax_max["slowest_decay_per_rad"]],
            ["best on the grid", g["best_eps"], g["best_k"], g["best_slowest_decay_per_rad"]],
        ], caption="Gain that maximises the slowest decay rate of the linearised spin"))
    else:
        s3.add("Best gain: undefined. The linearised spin about the max-moment axis keeps a neutral exponent "
               "at every gain on the grid (a repeated largest moment), so linear theory offers no optimum; "
               "a choice of gain needs the full simulation (detumble time against the gain).")
    secs.append(s3)
    secs.append(gain_design_section(n.gain_design, current_gain=n.gain["current_k"],
                                    linear_best=n.gain["best_k"] if math.isfinite(n.gain["best_k"]) else None))

    s4 = Section("Periodic final motion")
    s4.add("Spin rate (|ω|/ω0) and deviation of the max-inertia axis from the orbit normal, from each "
           "prediction. The papers' formulas hold in their limits and for the field they were derived in (the "
           "near-polar and near-equatorial ones for the direct dipole, the cone spin for the cone field); "
           "bdot.averaged holds at every inclination (first order in the gain) for this satellite's field model.")
    rows = []
    for name, p in n.predictions.items():
        rows.append([name, _range(p.get("spin_rate_orbital")), _range(p.get("deviation_deg")),
                     p["small_parameter"], "yes" if p["applies"] else "outside its limit", p["verdict_vs_paper"]])
    s4.add(Table(["prediction", "spin rate [ω0]", "deviation [deg]", "small parameter", "applies here",
                  "derivation vs paper"], rows,
                 row_classes=["ok" if p["applies"] else "warn" for p in n.predictions.values()]))
    fm = n.final_motion
    if fm:
        s4.add(
            "Multipliers of the settled full-model motion: the one-orbit map of the compiled model is "
            f"linearised exactly (the chain rule through every RK4 step) after {fm['settle_orbits']:g} orbits and chained over "
            f"{fm['n_orbits']} orbits (QR method); each value is exp(Lyapunov exponent per orbit), which for a "
            "periodic motion is the modulus of a Floquet multiplier. The final motion of a triaxial body is "
            "quasi-periodic (spin and orbit incommensurate), so a neutral phase multiplier ≈ 1 may appear and is "
            "not a loss of stability; the quaternion renormalisation gives the multiplier 0."
        )
        rows = []
        for k, mu in enumerate(fm["multipliers_per_orbit"]):
            role = "quaternion norm (projected out)" if k == fm["normalisation_index"] else (
                "phase along the final torus (neutral)" if k == fm["phase_index"] else "perturbation")
            # the projected-out direction's multiplier is 0 in exact arithmetic: what the QR sums
            # give for it (1e-17 ...) is rounding, not a number to print
            rows.append([k + 1, "≈ 0 (rounding)" if k == fm["normalisation_index"] and mu < 1e-8 else mu, role])
        s4.add(Table(["#", "multiplier per orbit", "direction"], rows,
                     caption="Full model (compiled RK4 map, AD monodromy)"))
        s4.add(Table(["cone-model exp(2π Re λ_j)"], [[", ".join(f"{v:.4g}" for v in fm["cone_model_multipliers"])]]))
        s4.add(f"Margin: 1 − (largest perturbation multiplier) = {fm['margin']:.4g} per orbit.")
    avg = plots["avg"]
    if avg.t_s.size > 1:
        fig, ax = plt.subplots(figsize=(8, 3.6))
        ax.plot(avg.t_s / 3600, avg.deviation_deg, "o-")
        ax.set_xlabel("time of the averaging window [h]")
        ax.set_ylabel("predicted deviation [deg]")
        ax.set_title("Quasi-static averaged prediction over a day (Earth-rotating field)")
        s4.add(figure_from_matplotlib(fig, "Averaged-torque prediction of the spin-axis deviation over a day", "avg_day"))
    secs.append(s4)
    return secs, problems



def _range(v: Any) -> str:
    from magstab.validation.document import fmt

    if v is None:
        return "—"
    if isinstance(v, (list, tuple)):
        lo, hi = v
        return fmt(lo) if abs(hi - lo) < 1e-9 * max(1.0, abs(hi)) else f"{fmt(lo)} … {fmt(hi)}"
    return fmt(v)


