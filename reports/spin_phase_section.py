"""The report section of the cone spin's phase family (numbers from :mod:`magstab.reports.spin_phase`)."""

from __future__ import annotations

from typing import Any

from magstab.validation.document import Section, Table

__all__ = ["phase_section", "MEASURED_RTOL"]

#: A full-model time constant within this fraction of linear theory's is marked "ok".  The full
#: run's fit carries the nonlinear terms and the family's slow phase drift (~1 % here).
MEASURED_RTOL = 0.05


def phase_section(fam: dict[str, Any], orbit_period_s: float) -> Section:
    """The phase-family table and the worst member (the margin).

    Parameters
    ----------
    fam : dict
        :meth:`magstab.reports.spin_phase.PhaseFamily.to_dict`.
    orbit_period_s : float
        The case's orbit period [s] (time constants also in hours).
    """
    s = Section("Worst spin phase of the final spin (cone model)")
    derived = fam["derived_worst_alpha0_deg"]
    s.add(
        "In the cone field the final spin is a family: a spin at 2 ω0 about the max axis with any phase α0 of the "
        "body about it (the field is then fixed in the body). Members differ in where that field lies in the body, "
        "and so in how fast they damp a perturbation; the table above is the member α0 = 0 only. Each row below is "
        "one member: linear theory's slowest time constant to first order in eps "
        "(bdot.exponents.first_order.alpha0), from the eigenvalues of the linear system at this eps "
        "(spin_phase.linearized), from the Floquet multipliers of the full model's one-orbit map about the member "
        "(cone field, the exact derivative of the compiled RK4 map, step by step) and measured in a full simulation started near the member "
        "(decay of the per-orbit peak distance from the family over the run's second half)."
    )
    rows, classes = [], []
    h = orbit_period_s / 3600.0
    for r in fam["rows"]:
        tau = r["time_constant_eigen_orbits"]
        meas = r["time_constant_measured_orbits"]
        rows.append([r["alpha0_deg"], r["time_constant_first_order_orbits"], tau, tau * h,
                     r["time_constant_floquet_orbits"], meas])
        ok = meas is not None and abs(meas / tau - 1) <= MEASURED_RTOL
        classes.append("ok" if ok else "warn")
    s.add(Table(["α0 [deg]", "first order [orbits]", "linear, this eps [orbits]", "linear [h]",
                 "full model Floquet [orbits]", "full model measured [orbits]"], rows,
                caption="Slowest time constant of each member of the spin family (ok: measured within "
                        f"{MEASURED_RTOL:.0%} of the linear system's)", row_classes=classes))
    derived_text = (fam["derived_worst_reason"] if derived is None
                    else f"derived worst phase (spin_phase.worst_alpha0) α0 = {derived:g} deg")
    s.add(f"**Margin: the worst member** is α0 = {fam['worst_alpha0_deg']:g} deg ({derived_text}): time constant "
          f"{fam['worst_time_constant_orbits']:.3g} orbits = {fam['worst_time_constant_hours']:.3g} h. A perturbation of "
          "the final spin decays at least this fast whichever phase the spin settles in.")
    return s
