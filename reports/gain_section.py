"""The gain-design section of a report: detumble time against the gain from full simulations.

Rendering only; the numbers are :func:`magstab.validation.gain_design.gain_design`'s.  Used by the
-Bdot report (beside its linear-theory optimum) and by the report of any other law with a gain
(B-cross, with the Avanzini-Giulietti rule judged on the same batch; sampled -Bdot).
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from magstab.validation.document import Callout, Section, Table, figure_from_matplotlib  # noqa: E402

__all__ = ["gain_design_section"]


def _unit(g: dict[str, Any]) -> str:
    return g.get("gain_unit", "A m^2 s/T").replace("^2", "²")


def _time_cell(r: dict[str, Any]) -> str:
    if r["diverged"]:
        return "diverged"
    return "not within the run" if r["detumble_time_h"] is None else f"{r['detumble_time_h']:.3g}"


def _row(r: dict[str, Any], label: str = "") -> list[str]:
    sat = r.get("final_saturated_fraction")
    return [f"{r['gain']:.3g}{label}", _time_cell(r),
            "—" if r["detumble_time_orbits"] is None else f"{r['detumble_time_orbits']:.3g}",
            "—" if r["final_rate_omega0"] is None else f"{r['final_rate_omega0']:.3g}",
            "—" if r["final_spin_axis_to_orbit_normal_deg"] is None else f"{r['final_spin_axis_to_orbit_normal_deg']:.3g}",
            "—" if sat is None else f"{100 * sat:.3g}"]


def _figure(g: dict[str, Any], current_gain: float, linear_best: float | None, unit: str) -> Any:
    """Detumble time, final pointing and saturation against the gain, the range and the optimum marked."""
    rows, rec, pub = g["rows"], g["recommended"], g.get("published_rule")
    has_sat = any(r.get("final_saturated_fraction") is not None for r in rows)
    fig, axes = plt.subplots(3 if has_sat else 2, 1, figsize=(6.6, 7.2 if has_sat else 5.2), sharex=True)
    k = [r["gain"] for r in rows]

    def series(key: str, scale: float = 1.0) -> list[float]:
        return [float("nan") if r[key] is None else scale * r[key] for r in rows]

    axes[0].semilogx(k, series("detumble_time_h"), "o-", ms=3, label="full simulation")
    axes[0].set_ylabel("detumble time [h]")
    axes[1].semilogx(k, series("final_spin_axis_to_orbit_normal_deg"), "o-", ms=3, color="C1")
    axes[1].set_ylabel("last-orbit spin axis\nto orbit normal [deg]")
    if has_sat:
        axes[2].semilogx(k, series("final_saturated_fraction", 100.0), "o-", ms=3, color="C4")
        axes[2].set_ylabel("last orbit at the\ntorquer limit [%]")
    for j, ax in enumerate(axes):
        ax.axvline(current_gain, color="k", ls="--", lw=0.8, label="this case's gain" if j == 0 else None)
        if linear_best is not None:
            ax.axvline(linear_best, color="C2", ls=":", lw=1.2, label="linear-theory optimum (final spin)" if j == 0 else None)
        if rec:
            ax.axvspan(rec["k_min"], rec["k_max"], color="C2", alpha=0.18, label="recommended" if j == 0 else None)
        if pub:
            ax.axvline(pub["k_min"], color="C3", lw=1, label="Avanzini–Giulietti rule" if j == 0 else None)
        for edge in (k[0], k[-1]) if k else ():
            ax.axvline(edge, color="0.6", lw=0.6)
    axes[-1].set_xlabel(f"gain k [{unit}]  (grey lines: ends of the grid)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def gain_design_section(g: dict[str, Any], *, current_gain: float, linear_best: float | None = None) -> Section:
    """Detumble time and final spin against the gain, from full simulations of this case.

    Parameters
    ----------
    g : dict
        :func:`magstab.validation.gain_design.gain_design`'s result.
    current_gain : float
        The case's gain.
    linear_best : float, optional
        Linear theory's optimum of the final spin (the continuous -Bdot law), drawn beside.
    """
    unit = _unit(g)
    sec = Section("Gain design from full simulations of this satellite")
    sat = "ideal torquers" if g["saturation_A_m2"] is None else f"torquers saturating at {g['saturation_A_m2']:g} A m²"
    grid = g.get("grid", "")
    sec.add(
        f"The case itself (its initial rate, field model and {sat}) at {len(g['rows'])} gains, {g['orbits']:g} orbits "
        f"each, batched through one compiled model. The grid is fixed by the satellite, not by the gain in the file: "
        f"{grid}. Detumble time: from when |ω| stays below {g['threshold_deg_s']:g} deg/s."
        + (f" Left out (beyond RK4's stability at run.step_s): {', '.join(f'{x:.3g}' for x in g['left_out_unstable'])}."
           if g.get("left_out_unstable") else "")
    )
    rec = g["recommended"]
    rows = [_row(r) for r in g["rows"]]
    inside = set(rec.get("grid_points", [])) if rec else set()
    classes = ["ok" if r["gain"] in inside else "" for r in g["rows"]]
    pub = g.get("published_rule")
    if pub:
        for r in pub["rows"]:
            rows.append(_row(r, " (Avanzini–Giulietti)"))
            classes.append("")
    sec.add(Table([f"k [{unit}]", "detumble [h]", "detumble [orbits]", "last-orbit rate [ω0]",
                   "spin axis to orbit normal [deg]", "last orbit saturated [%]"], rows,
                  caption="Full simulations of this case against the gain", row_classes=classes))
    sec.add(figure_from_matplotlib(_figure(g, current_gain, linear_best, unit),
                                   "Detumble time, final pointing and saturation against the gain", "gain_design"))
    if rec:
        edge = (" The range reaches an end of the grid: it may continue beyond it." if rec.get("at_grid_edge") else "")
        edge += " The shortest time is at an end of the grid: the best gain may lie outside it." if g["best_at_grid_edge"] else ""
        sec.add(f"Recommended gain: {rec['k_min']:.3g} .. {rec['k_max']:.3g} {unit} ({rec['criterion']}).{edge}")
    else:
        edge = " The shortest time is at an end of the grid." if g["best_at_grid_edge"] else ""
        sec.add(f"No recommendation: {g['reason']}.{edge}")
    if linear_best is not None:
        sec.add(_linear_note(g, linear_best, unit))
    if pub:
        lo, hi = pub["xi_m_deg"]
        xi = f"ξ_m = {lo:.4g} deg" if abs(hi - lo) < 1e-9 else f"ξ_m = {lo:.4g} .. {hi:.4g} deg over a day"
        k = f"{pub['k_min']:.3g}" if abs(pub["k_max"] - pub["k_min"]) < 1e-12 * pub["k_max"] else f"{pub['k_min']:.3g} .. {pub['k_max']:.3g}"
        sec.add(f"Published rule (Avanzini & Giulietti): k = 2 n (1 + sin ξ_m) J_min = {k} {unit} "
                f"(n = {pub['mean_motion_rad_s']:.4g} rad/s, {xi}, J_min = {pub['J_min_kg_m2']:.4g} kg m²). "
                f"Its premises: {pub['assumptions']}. Source: {pub['source']}.")
        # a refuted published rule is a finding about the rule, not a problem of the satellite
        kind = "ok" if pub["verdict"] == "confirmed" else "warn"
        sec.add(Callout(kind, f"Avanzini–Giulietti rule {pub['verdict']} on this case: {pub['reason']}."))
    return sec


def _linear_note(g: dict[str, Any], linear_best: float, unit: str) -> str:
    """Where linear theory's optimum falls against the full simulations, and why they differ."""
    rows = [r for r in g["rows"]]
    near = min(rows, key=lambda r: abs(math.log(r["gain"] / linear_best))) if rows else None
    rec = g["recommended"]
    where = ("inside" if rec and rec["k_min"] <= linear_best <= rec["k_max"] else
             "below" if rec and linear_best < rec["k_min"] else "above" if rec else "beside")
    at = ("" if near is None else
          f" At the grid gain nearest to it ({near['gain']:.3g}) the detumble takes "
          f"{'longer than the run' if near['detumble_time_h'] is None else format(near['detumble_time_h'], '.3g') + ' h'}"
          + ("" if near["final_spin_axis_to_orbit_normal_deg"] is None else
             f" and the spin axis ends {near['final_spin_axis_to_orbit_normal_deg']:.3g} deg from the orbit normal") + ".")
    return (f"Linear theory's optimum, k = {linear_best:.3g} {unit}, lies {where} the recommended range. It maximises the "
            "slowest decay rate of small perturbations of the *final* spin (linearised cone model, ideal torquers); "
            "the detumble from a tumble is a large-amplitude transient, damped at a rate that grows with k|B|²/J until "
            "the body follows the field, and the final pointing (a forced motion of order eps) worsens as the gain "
            "grows: the two questions have different optimal gains." + at)
